-- Row ids are never handed out twice: a hand, example or model registered after a delete
-- gets a new id, so nothing keyed by an old id (a client's cached id, an `after=` cursor,
-- the server's model cache) can point at the new row. SQLite reuses the largest rowid of
-- a plain INTEGER PRIMARY KEY after a delete; AUTOINCREMENT does not. SQLite cannot add
-- AUTOINCREMENT to a table, so each is rebuilt: new tables (children referencing the new
-- parent), rows copied with their ids (sqlite_sequence starts past the largest), the old
-- tables dropped children first (no cascade fires), the new ones renamed (the references
-- follow the rename).
CREATE TABLE hands_v2 (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    name        TEXT NOT NULL UNIQUE,
    plugin      TEXT NOT NULL,
    params      TEXT NOT NULL,                 -- JSON, validated by the plugin
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE examples_v2 (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    hand_id     INTEGER NOT NULL REFERENCES hands_v2(id) ON DELETE CASCADE,
    object      TEXT NOT NULL,                 -- JSON: contour or points, center_of_mass, name
    contacts    TEXT NOT NULL,                 -- JSON array of indices into the object's points
    joints      TEXT,                          -- JSON object, joint name -> value
    label       TEXT NOT NULL CHECK (label IN ('good', 'bad')),
    task        TEXT NOT NULL,
    operator    TEXT,
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
);

CREATE TABLE models_v2 (
    id          INTEGER PRIMARY KEY AUTOINCREMENT,
    hand_id     INTEGER NOT NULL REFERENCES hands_v2(id) ON DELETE CASCADE,
    task        TEXT NOT NULL,
    version     INTEGER NOT NULL,
    bundle      TEXT NOT NULL,                 -- JSON ModelBundle
    stats       TEXT NOT NULL,                 -- JSON TrainingStats
    active      INTEGER NOT NULL DEFAULT 0 CHECK (active IN (0, 1)),
    created_at  TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
    UNIQUE (hand_id, task, version)
);

INSERT INTO hands_v2 (id, name, plugin, params, created_at)
    SELECT id, name, plugin, params, created_at FROM hands;
INSERT INTO examples_v2 (id, hand_id, object, contacts, joints, label, task, operator, created_at)
    SELECT id, hand_id, object, contacts, joints, label, task, operator, created_at FROM examples;
INSERT INTO models_v2 (id, hand_id, task, version, bundle, stats, active, created_at)
    SELECT id, hand_id, task, version, bundle, stats, active, created_at FROM models;

DROP TABLE models;
DROP TABLE examples;
DROP TABLE hands;

ALTER TABLE hands_v2 RENAME TO hands;
ALTER TABLE examples_v2 RENAME TO examples;
ALTER TABLE models_v2 RENAME TO models;

CREATE INDEX examples_by_hand_task ON examples (hand_id, task, id);
CREATE UNIQUE INDEX models_one_active ON models (hand_id, task) WHERE active = 1;
