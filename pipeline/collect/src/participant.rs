//! Who a participant is and how they finish, without calling either
//! platform's API: arrivals from Amazon Mechanical Turk (`workerId`,
//! `assignmentId`, `hitId`, `turkSubmitTo`; a preview while the assignment
//! is `ASSIGNMENT_ID_NOT_AVAILABLE`), Prolific (`PROLIFIC_PID`, `STUDY_ID`,
//! `SESSION_ID`) or an invite link (`invite`); the way back (MTurk's
//! external-submit form, Prolific's completion redirect, or a code); and
//! the session token the server signs so that a participant can only ever
//! write as themselves.
//!
//! Every id is checked before it goes anywhere: 1 to 64 characters of
//! `A-Z a-z 0-9 - _`, so none can reach SQL as text or a path on disk.

use base64::Engine;
use base64::engine::general_purpose::URL_SAFE_NO_PAD;
use hmac::{Hmac, Mac};
use serde::{Deserialize, Serialize};
use sha2::Sha256;

use crate::error::CollectError;

/// Where a participant came from.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "platform", rename_all = "lowercase")]
pub enum Arrival {
    /// Amazon Mechanical Turk (an ExternalQuestion HIT).
    MTurk {
        /// `workerId`.
        worker_id: String,
        /// `assignmentId`; `None` in preview.
        assignment_id: Option<String>,
        /// `hitId`.
        hit_id: String,
        /// `turkSubmitTo`: MTurk's or its sandbox's address.
        submit_to: String,
    },
    /// Prolific.
    Prolific {
        /// `PROLIFIC_PID`.
        participant_id: String,
        /// `STUDY_ID`.
        study_id: String,
        /// `SESSION_ID`.
        session_id: String,
    },
    /// An invite link's code.
    Invite {
        /// The code.
        code: String,
    },
}

/// MTurk's placeholder assignment id while a worker previews a HIT.
pub const MTURK_PREVIEW: &str = "ASSIGNMENT_ID_NOT_AVAILABLE";

/// Refuses an id that is not 1-64 of `A-Z a-z 0-9 - _` (it is not echoed:
/// it may be anything a stranger typed).
pub(crate) fn check_id(what: &str, v: &str) -> Result<(), CollectError> {
    if v.is_empty()
        || v.len() > 64
        || !v
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
    {
        return Err(CollectError::Refused(format!(
            "{what} must be 1-64 of A-Z a-z 0-9 - _ (got {} characters)",
            v.chars().count()
        )));
    }
    Ok(())
}

fn id(what: &str, v: Option<&str>) -> Result<String, CollectError> {
    let v = v.ok_or_else(|| CollectError::Refused(format!("the link has no {what}")))?;
    check_id(what, v)?;
    Ok(v.to_string())
}

impl Arrival {
    /// Reads an arrival from a link's query parameters (already decoded).
    ///
    /// ```
    /// use homeseek_collect::Arrival;
    /// let q = [("workerId", "A1B2C3D4E5"), ("assignmentId", "ASSIGNMENT_ID_NOT_AVAILABLE"),
    ///          ("hitId", "3HIT"), ("turkSubmitTo", "https://workersandbox.mturk.com")];
    /// let a = Arrival::from_query(&q).unwrap();
    /// assert!(a.is_preview());
    /// assert!(Arrival::from_query(&[("PROLIFIC_PID", "x'; DROP TABLE--")]).is_err());
    /// ```
    pub fn from_query(params: &[(&str, &str)]) -> Result<Arrival, CollectError> {
        let get = |k: &str| params.iter().find(|(n, _)| *n == k).map(|(_, v)| *v);
        if get("workerId").is_some() || get("assignmentId").is_some() {
            let assignment = get("assignmentId");
            let submit_to = get("turkSubmitTo")
                .ok_or_else(|| CollectError::Refused("the link has no turkSubmitTo".into()))?;
            if !matches!(
                submit_to,
                "https://www.mturk.com" | "https://workersandbox.mturk.com"
            ) {
                return Err(CollectError::Refused(format!(
                    "turkSubmitTo {submit_to:?} is neither MTurk nor its sandbox"
                )));
            }
            let preview = assignment == Some(MTURK_PREVIEW);
            return Ok(Arrival::MTurk {
                // A preview carries no worker.
                worker_id: if preview && get("workerId").is_none() {
                    String::new()
                } else {
                    id("workerId", get("workerId"))?
                },
                assignment_id: if preview {
                    None
                } else {
                    Some(id("assignmentId", assignment)?)
                },
                hit_id: id("hitId", get("hitId"))?,
                submit_to: submit_to.to_string(),
            });
        }
        if get("PROLIFIC_PID").is_some() {
            return Ok(Arrival::Prolific {
                participant_id: id("PROLIFIC_PID", get("PROLIFIC_PID"))?,
                study_id: id("STUDY_ID", get("STUDY_ID"))?,
                session_id: id("SESSION_ID", get("SESSION_ID"))?,
            });
        }
        if get("invite").is_some() {
            return Ok(Arrival::Invite {
                code: id("invite", get("invite"))?,
            });
        }
        Err(CollectError::Refused(
            "the link names no MTurk assignment, Prolific session or invite".into(),
        ))
    }

    /// Whether this is an MTurk preview (show the task, start nothing).
    pub fn is_preview(&self) -> bool {
        matches!(
            self,
            Arrival::MTurk {
                assignment_id: None,
                ..
            }
        )
    }

    /// The participant's identity across sessions: one per person and
    /// platform (what per-participant limits and "never the same episode
    /// twice" count by).
    pub fn participant_key(&self) -> String {
        match self {
            Arrival::MTurk { worker_id, .. } => format!("mturk:{worker_id}"),
            Arrival::Prolific { participant_id, .. } => format!("prolific:{participant_id}"),
            Arrival::Invite { code } => format!("invite:{code}"),
        }
    }

    /// How the participant finishes once the server has accepted their
    /// work and the completion `code`.
    pub fn completion(&self, code: &str) -> Completion {
        match self {
            Arrival::MTurk {
                assignment_id,
                submit_to,
                ..
            } => Completion::MTurkForm {
                action: format!("{submit_to}/mturk/externalSubmit"),
                assignment_id: assignment_id.clone().unwrap_or_default(),
                code: code.to_string(),
            },
            Arrival::Prolific { .. } => Completion::Redirect {
                url: format!("https://app.prolific.com/submissions/complete?cc={code}"),
                code: code.to_string(),
            },
            Arrival::Invite { .. } => Completion::Code {
                code: code.to_string(),
            },
        }
    }
}

/// How a participant is sent back.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Completion {
    /// POST a form to MTurk (`assignmentId` and the code as an answer).
    #[serde(rename = "mturk_form")]
    MTurkForm {
        /// The form's action.
        action: String,
        /// The assignment.
        assignment_id: String,
        /// The completion code, sent as the `code` answer.
        code: String,
    },
    /// Send the browser to this address (Prolific's completion URL).
    Redirect {
        /// The address.
        url: String,
        /// The completion code in it (shown too, to paste if need be).
        code: String,
    },
    /// Show this code to copy.
    Code {
        /// The code.
        code: String,
    },
}

/// What a session token says: who, since when, until when, and a number
/// the server counts up so an old token cannot be replayed after a new one
/// was issued.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Claims {
    /// The participant (`Arrival::participant_key`).
    pub participant: String,
    /// The server's session id.
    pub session: String,
    /// Issue number of this token for the session.
    pub nonce: u64,
    /// Expiry, ms since the Unix epoch.
    pub expires_ms: i64,
}

/// Signs and checks session tokens with HMAC-SHA-256 under the server's
/// secret: `base64url(claims JSON) . base64url(MAC)`.
pub struct Signer {
    key: Vec<u8>,
}

impl Signer {
    /// A signer with `secret` (at least 32 bytes).
    pub fn new(secret: &[u8]) -> Result<Signer, CollectError> {
        if secret.len() < 32 {
            return Err(CollectError::Refused(format!(
                "the server secret has {} bytes; it needs at least 32",
                secret.len()
            )));
        }
        Ok(Signer {
            key: secret.to_vec(),
        })
    }

    fn mac(&self, data: &[u8]) -> Hmac<Sha256> {
        let mut m = Hmac::<Sha256>::new_from_slice(&self.key).expect("HMAC takes any key length");
        m.update(data);
        m
    }

    /// A token for `claims`.
    ///
    /// ```
    /// use homeseek_collect::{Claims, Signer};
    /// let s = Signer::new(&[7u8; 32]).unwrap();
    /// let c = Claims { participant: "mturk:A1".into(), session: "s1".into(), nonce: 1, expires_ms: 10_000 };
    /// let t = s.sign(&c);
    /// assert_eq!(s.verify(&t, 5_000).unwrap(), c);
    /// assert!(s.verify(&t, 20_000).is_err()); // expired
    /// ```
    pub fn sign(&self, claims: &Claims) -> String {
        let body = URL_SAFE_NO_PAD.encode(serde_json::to_vec(claims).expect("claims serialise"));
        let tag = URL_SAFE_NO_PAD.encode(self.mac(body.as_bytes()).finalize().into_bytes());
        format!("{body}.{tag}")
    }

    /// A completion code for `session`: 12 upper-case hex digits of its
    /// MAC, so a researcher holding the secret can tell a real one from a
    /// guess, and no two sessions share one.
    ///
    /// ```
    /// use homeseek_collect::Signer;
    /// let s = Signer::new(&[7u8; 32]).unwrap();
    /// let c = s.code("mturk:3ASSIGN");
    /// assert_eq!(c.len(), 12);
    /// assert_ne!(c, s.code("mturk:3OTHER"));
    /// ```
    pub fn code(&self, session: &str) -> String {
        let mac = self
            .mac(format!("completion:{session}").as_bytes())
            .finalize();
        mac.into_bytes()
            .iter()
            .take(6)
            .map(|b| format!("{b:02X}"))
            .collect()
    }

    /// The claims of `token` if this server signed it and it has not
    /// expired at `now_ms`; whether its nonce is the session's current one
    /// is the caller's check.
    pub fn verify(&self, token: &str, now_ms: i64) -> Result<Claims, CollectError> {
        let bad = |why: &str| CollectError::Refused(format!("session token: {why}"));
        if token.len() > 2048 {
            return Err(bad("too long"));
        }
        let (body, tag) = token.split_once('.').ok_or_else(|| bad("malformed"))?;
        let tag = URL_SAFE_NO_PAD.decode(tag).map_err(|_| bad("malformed"))?;
        // Constant-time comparison.
        self.mac(body.as_bytes())
            .verify_slice(&tag)
            .map_err(|_| bad("not signed by this server"))?;
        let json = URL_SAFE_NO_PAD.decode(body).map_err(|_| bad("malformed"))?;
        let claims: Claims = serde_json::from_slice(&json).map_err(|_| bad("malformed"))?;
        if claims.expires_ms <= now_ms {
            return Err(bad("expired"));
        }
        Ok(claims)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn claims() -> Claims {
        Claims {
            participant: "prolific:5f1a".into(),
            session: "sess-1".into(),
            nonce: 3,
            expires_ms: 1_000_000,
        }
    }

    #[test]
    fn tokens_are_refused_when_forged_altered_expired_or_from_another_server() {
        let s = Signer::new(b"0123456789abcdef0123456789abcdef").unwrap();
        let t = s.sign(&claims());
        assert_eq!(s.verify(&t, 0).unwrap(), claims());
        let other = Signer::new(b"fedcba9876543210fedcba9876543210").unwrap();
        assert!(
            other
                .verify(&t, 0)
                .unwrap_err()
                .to_string()
                .contains("not signed")
        );
        // Another participant's claims under the old signature.
        let (_, tag) = t.split_once('.').unwrap();
        let mut c = claims();
        c.participant = "prolific:someone-else".into();
        let body = URL_SAFE_NO_PAD.encode(serde_json::to_vec(&c).unwrap());
        assert!(s.verify(&format!("{body}.{tag}"), 0).is_err());
        assert!(
            s.verify(&t, 1_000_000)
                .unwrap_err()
                .to_string()
                .contains("expired")
        );
        for junk in ["", ".", "a.b", "no-dot", &"x".repeat(5000)] {
            assert!(s.verify(junk, 0).is_err(), "{junk:?}");
        }
        assert!(Signer::new(b"short").is_err());
    }

    #[test]
    fn arrivals_from_each_platform_and_hostile_ids() {
        let mturk = Arrival::from_query(&[
            ("workerId", "A1B2C3D4E5F6"),
            ("assignmentId", "3ASSIGN"),
            ("hitId", "3HIT"),
            ("turkSubmitTo", "https://www.mturk.com"),
        ])
        .unwrap();
        assert!(!mturk.is_preview());
        assert_eq!(mturk.participant_key(), "mturk:A1B2C3D4E5F6");
        assert_eq!(
            mturk.completion("C0DE"),
            Completion::MTurkForm {
                action: "https://www.mturk.com/mturk/externalSubmit".into(),
                assignment_id: "3ASSIGN".into(),
                code: "C0DE".into()
            }
        );
        let prolific = Arrival::from_query(&[
            ("PROLIFIC_PID", "5f1a"),
            ("STUDY_ID", "st"),
            ("SESSION_ID", "se"),
        ])
        .unwrap();
        assert_eq!(
            prolific.completion("C0DE"),
            Completion::Redirect {
                url: "https://app.prolific.com/submissions/complete?cc=C0DE".into(),
                code: "C0DE".into()
            }
        );
        assert_eq!(
            Arrival::from_query(&[("invite", "lab-7")])
                .unwrap()
                .completion("X"),
            Completion::Code { code: "X".into() }
        );
        // A preview has no worker and starts nothing.
        let preview = Arrival::from_query(&[
            ("assignmentId", MTURK_PREVIEW),
            ("hitId", "3HIT"),
            ("turkSubmitTo", "https://workersandbox.mturk.com"),
        ])
        .unwrap();
        assert!(preview.is_preview());
        for (k, v) in [
            ("workerId", "A1'; DROP TABLE participants; --"),
            ("workerId", "../../etc/passwd"),
            ("workerId", ""),
            ("PROLIFIC_PID", "x".repeat(65).as_str()),
            ("invite", "a b"),
        ] {
            let mut q = vec![(k, v)];
            if k == "workerId" {
                q.extend([
                    ("assignmentId", "3A"),
                    ("hitId", "3H"),
                    ("turkSubmitTo", "https://www.mturk.com"),
                ]);
            }
            assert!(Arrival::from_query(&q).is_err(), "{k}={v:?}");
        }
        // Only MTurk's own addresses take the completion form.
        assert!(
            Arrival::from_query(&[
                ("workerId", "A1"),
                ("assignmentId", "3A"),
                ("hitId", "3H"),
                ("turkSubmitTo", "https://evil.example"),
            ])
            .is_err()
        );
        assert!(Arrival::from_query(&[("utm_source", "x")]).is_err());
    }
}
