//! The page: HTML, CSS and the JavaScript glue, embedded so that any server
//! (`homeseek view`, the collection server) serves the same files.

/// `index.html`.
pub const INDEX_HTML: &str = include_str!("../web/index.html");
/// `client.js`: keyboard, canvas, fetch and storage; no rules.
pub const CLIENT_JS: &str = include_str!("../web/client.js");
/// `style.css`.
pub const STYLE_CSS: &str = include_str!("../web/style.css");
/// The wasm file's name, as the page fetches it.
pub const WASM_NAME: &str = "homeseek_client.wasm";
