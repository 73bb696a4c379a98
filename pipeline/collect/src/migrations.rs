//! The database schema, as numbered migrations applied in order, each in
//! one transaction, recorded in `homeseek_migrations`. The SQL is the
//! subset SQLite and PostgreSQL share (TEXT, BIGINT, primary keys), so one
//! code path serves both.

/// `(version, statements)`, oldest first. Never edit a released one: add
/// the next.
pub(crate) const MIGRATIONS: &[(i64, &[&str])] = &[
    (
        1,
        &[
            // One row per recording the server has seen a chunk of; `header` is
            // the first chunk's header, which every later chunk must repeat.
            "CREATE TABLE recordings (
            recording_id TEXT PRIMARY KEY,
            task TEXT NOT NULL,
            episode_id TEXT NOT NULL,
            header TEXT NOT NULL,
            state TEXT NOT NULL,
            created_ms BIGINT NOT NULL,
            submitted_ms BIGINT
        )",
            // Every acknowledged chunk, as the canonical JSON it was checked as.
            "CREATE TABLE chunks (
            recording_id TEXT NOT NULL REFERENCES recordings (recording_id),
            seq BIGINT NOT NULL,
            first_step BIGINT NOT NULL,
            steps BIGINT NOT NULL,
            last BIGINT NOT NULL,
            body TEXT NOT NULL,
            PRIMARY KEY (recording_id, seq)
        )",
            // A recording whose last chunk arrived: assembled, awaiting or past
            // validation by replay.
            "CREATE TABLE submissions (
            recording_id TEXT PRIMARY KEY REFERENCES recordings (recording_id),
            recording TEXT NOT NULL,
            steps BIGINT NOT NULL,
            validation TEXT NOT NULL,
            reason TEXT,
            validated_ms BIGINT
        )",
            "CREATE INDEX submissions_by_validation ON submissions (validation)",
        ],
    ),
    (
        2,
        &[
            // A study: one task's episodes, each wanted `quota` times, with the
            // per-participant limits and how long a reservation holds.
            "CREATE TABLE studies (
            study_id TEXT PRIMARY KEY,
            task TEXT NOT NULL,
            quota BIGINT NOT NULL,
            per_day BIGINT NOT NULL,
            total BIGINT NOT NULL,
            reservation_ms BIGINT NOT NULL,
            created_ms BIGINT NOT NULL
        )",
            "CREATE TABLE study_episodes (
            study_id TEXT NOT NULL REFERENCES studies (study_id),
            episode_id TEXT NOT NULL,
            position BIGINT NOT NULL,
            episode TEXT NOT NULL,
            PRIMARY KEY (study_id, episode_id)
        )",
            "CREATE TABLE participants (
            participant TEXT PRIMARY KEY,
            blocked BIGINT NOT NULL,
            reason TEXT,
            first_seen_ms BIGINT NOT NULL
        )",
            // Who plays which episode: `reserved` until it expires (neither
            // platform reports a returned task) or is `submitted`.
            "CREATE TABLE assignments (
            assignment_id TEXT PRIMARY KEY,
            study_id TEXT NOT NULL REFERENCES studies (study_id),
            episode_id TEXT NOT NULL,
            participant TEXT NOT NULL REFERENCES participants (participant),
            state TEXT NOT NULL,
            reserved_ms BIGINT NOT NULL,
            expires_ms BIGINT NOT NULL
        )",
            "CREATE INDEX assignments_by_episode ON assignments (study_id, episode_id, state)",
            "CREATE INDEX assignments_by_participant ON assignments (participant, reserved_ms)",
        ],
    ),
    (
        3,
        &[
            // What a participant sees around the episodes, and how they finish.
            "ALTER TABLE studies ADD COLUMN per_session BIGINT NOT NULL DEFAULT 1",
            "ALTER TABLE studies ADD COLUMN completion_code TEXT NOT NULL DEFAULT ''",
            "ALTER TABLE studies ADD COLUMN training TEXT",
            "ALTER TABLE studies ADD COLUMN consent TEXT NOT NULL DEFAULT ''",
            "ALTER TABLE studies ADD COLUMN instructions TEXT NOT NULL DEFAULT ''",
            // The export's salt: participants are exported as a salted hash.
            "ALTER TABLE studies ADD COLUMN salt TEXT NOT NULL DEFAULT ''",
            // One visit from a platform: an MTurk assignment, a Prolific
            // session, an invite code in a study. `nonce` counts the tokens
            // issued (only the newest writes); `stage` is where the flow is.
            "CREATE TABLE sessions (
            session_id TEXT PRIMARY KEY,
            study_id TEXT NOT NULL REFERENCES studies (study_id),
            participant TEXT NOT NULL REFERENCES participants (participant),
            arrival TEXT NOT NULL,
            nonce BIGINT NOT NULL,
            stage TEXT NOT NULL,
            done BIGINT NOT NULL,
            feedback TEXT,
            completion_code TEXT,
            created_ms BIGINT NOT NULL,
            finished_ms BIGINT
        )",
            "ALTER TABLE assignments ADD COLUMN session_id TEXT",
            // The validation report and the researcher's decision.
            "ALTER TABLE submissions ADD COLUMN success BIGINT",
            "ALTER TABLE submissions ADD COLUMN spl DOUBLE PRECISION",
            "ALTER TABLE submissions ADD COLUMN flags TEXT",
            "ALTER TABLE submissions ADD COLUMN review TEXT NOT NULL DEFAULT 'unreviewed'",
            "ALTER TABLE submissions ADD COLUMN review_reason TEXT",
            "ALTER TABLE submissions ADD COLUMN reviewed_ms BIGINT",
            // The episode a recording's chunks are for: a submission is its
            // chunks assembled under it, so the assembled recording is not
            // stored twice (`submissions.recording` stays empty from here on).
            "ALTER TABLE recordings ADD COLUMN episode TEXT",
            // The chunk marked last, once it is in: until then no chunk can
            // complete the recording, and none may follow it.
            "ALTER TABLE recordings ADD COLUMN last_seq BIGINT",
            // Server-wide settings: the token secret, the admin token.
            "CREATE TABLE settings (name TEXT PRIMARY KEY, value TEXT NOT NULL)",
        ],
    ),
];

/// The newest schema version this build knows.
pub(crate) fn latest() -> i64 {
    MIGRATIONS.last().map_or(0, |m| m.0)
}
