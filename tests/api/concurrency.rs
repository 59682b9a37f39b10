//! Many writers at once: no example lost, no 5xx.

use super::examples::with_hand;
use serde_json::json;

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn sixteen_clients_post_examples_while_another_trains() {
    let app = std::sync::Arc::new(with_hand().await);
    let square = json!([[0.0, 0.0], [0.04, 0.0], [0.04, 0.04], [0.0, 0.04]]);
    let example = json!({"object": {"contour": square}, "contacts": [0, 2]});
    // Enough to train on from the start.
    for _ in 0..3 {
        assert_eq!(
            app.post_json("/v1/hands/jaw/examples", &example)
                .await
                .status()
                .as_u16(),
            201
        );
    }
    let mut tasks = Vec::new();
    for _ in 0..16 {
        let app = app.clone();
        let example = example.clone();
        tasks.push(tokio::spawn(async move {
            let mut statuses = Vec::new();
            for _ in 0..10 {
                statuses.push(
                    app.post_json("/v1/hands/jaw/examples", &example)
                        .await
                        .status()
                        .as_u16(),
                );
            }
            statuses
        }));
    }
    let trainer = {
        let app = app.clone();
        tokio::spawn(async move {
            let mut statuses = Vec::new();
            for _ in 0..3 {
                statuses.push(
                    app.post_json("/v1/hands/jaw/train", &json!({}))
                        .await
                        .status()
                        .as_u16(),
                );
            }
            statuses
        })
    };
    for t in tasks {
        assert!(t.await.unwrap().iter().all(|&s| s == 201));
    }
    assert!(trainer.await.unwrap().iter().all(|&s| s == 201));
    let page: serde_json::Value = app
        .get("/v1/hands/jaw/examples?limit=1000")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(page["examples"].as_array().unwrap().len(), 3 + 16 * 10);
    let models: serde_json::Value = app.get("/v1/hands/jaw/models").await.json().await.unwrap();
    assert_eq!(models.as_array().unwrap().len(), 3);
    assert_eq!(
        models
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| m["active"] == true)
            .count(),
        1
    );
}
