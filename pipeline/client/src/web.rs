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

/// `index.html` as another server's page: `page` names it (the page's
/// `data-page`; `client.js` runs `homeseek view`'s menu only on `"view"`),
/// `head` goes into `<head>` (a `<base href="/">` for pages served below
/// the root), `sections` into `<main>` before the stage, and a script tag
/// per name in `scripts` after `client.js`.
///
/// ```
/// let html = homeseek_client::web::page("study", "<base href=\"/\">", "<section id=\"consent\"></section>", &["study.js"]);
/// assert!(html.contains("data-page=\"study\""));
/// assert!(html.contains("<script src=\"study.js\"></script>"));
/// assert!(html.find("id=\"consent\"").unwrap() < html.find("id=\"stage\"").unwrap());
/// ```
pub fn page(page: &str, head: &str, sections: &str, scripts: &[&str]) -> String {
    let tags: String = scripts
        .iter()
        .map(|s| format!("<script src=\"{s}\"></script>\n"))
        .collect();
    INDEX_HTML
        .replace("data-page=\"view\"", &format!("data-page=\"{page}\""))
        .replace("<!--homeseek:head-->", head)
        .replace("<!--homeseek:sections-->", sections)
        .replace("<!--homeseek:scripts-->", &tags)
}
