-- Hands (a plugin with validated parameters), the examples operators give for them, and the
-- models trained from those examples, per task.
CREATE TABLE hands (
    id          INTEGER PRIMARY KEY,
    name        TEXT NOT NULL UNIQUE,
    plugin      TEXT NOT NULL,
    params      TEXT NOT NULL,                 -- JSON, validated by the plugin
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE examples (
    id          INTEGER PRIMARY KEY,
    hand_id     INTEGER NOT NULL REFERENCES hands(id) ON DELETE CASCADE,
    object      TEXT NOT NULL,                 -- JSON: contour, center_of_mass, name
    contacts    TEXT NOT NULL,                 -- JSON array of indices into the object's points
    joints      TEXT,                          -- JSON object, joint name -> value
    label       TEXT NOT NULL CHECK (label IN ('good', 'bad')),
    task        TEXT NOT NULL,
    operator    TEXT,
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);
CREATE INDEX examples_by_hand_task ON examples (hand_id, task, id);

CREATE TABLE models (
    id          INTEGER PRIMARY KEY,
    hand_id     INTEGER NOT NULL REFERENCES hands(id) ON DELETE CASCADE,
    task        TEXT NOT NULL,
    version     INTEGER NOT NULL,
    bundle      TEXT NOT NULL,                 -- JSON ModelBundle
    stats       TEXT NOT NULL,                 -- JSON TrainingStats
    active      INTEGER NOT NULL DEFAULT 0 CHECK (active IN (0, 1)),
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    UNIQUE (hand_id, task, version)
);
CREATE UNIQUE INDEX models_one_active ON models (hand_id, task) WHERE active = 1;
