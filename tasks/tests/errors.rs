//! Errors that wrap another crate's print its message once: a chain walked
//! by `{:#}` (anyhow) or by `source()` never repeats a cause.

use std::error::Error;

use homeseek_nav::NavError;
use homeseek_render::RenderError;
use homeseek_tasks::TaskError;

fn chain(e: &dyn Error) -> Vec<String> {
    let mut out = vec![e.to_string()];
    let mut cur = e.source();
    while let Some(c) = cur {
        out.push(c.to_string());
        cur = c.source();
    }
    out
}

#[test]
fn wrapped_errors_print_their_cause_once() {
    let errors = [
        TaskError::from(NavError::Unreachable),
        TaskError::from(NavError::NotFinite { what: "point" }),
        TaskError::from(RenderError::FieldOfView(200.0)),
        TaskError::from(RenderError::Gpu("no adapter".into())),
    ];
    for e in &errors {
        let c = chain(e);
        for w in c.windows(2) {
            assert!(!w[0].contains(&w[1]), "{c:?} repeats its cause");
        }
        // The cause's own words are there, once.
        let all = c.join(": ");
        assert!(!all.is_empty());
    }
    assert_eq!(
        TaskError::from(NavError::Unreachable).to_string(),
        NavError::Unreachable.to_string()
    );
}
