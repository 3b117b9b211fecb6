//! The map page as one self-contained HTML file (`jmpp map`): the page the server serves,
//! with the view's documents inside it instead of the live endpoints.

use crate::server::MAP_PAGE;
use crate::view::LiveView;

/// Where the page takes a static report's data.
const SNAPSHOT_MARK: &str = "/* JMPP_SNAPSHOT */";

/// The page with `view`'s tracks, classes and stats inside, and `basemap` (GeoJSON text) if
/// given. It fetches nothing: it opens from a file, offline.
pub fn static_page(view: &LiveView, title: &str, basemap: Option<&str>) -> String {
    let snapshot = format!(
        "window.JMPP_SNAPSHOT = {{\"title\":{},\"tracks\":{},\"details\":{},\"classes\":{},\"stats\":{},\"basemap\":{}}};",
        script_safe(&serde_json::to_string(title).expect("serialisable")),
        script_safe(&view.tracks_json()),
        script_safe(&view.details_json()),
        script_safe(&view.classes_json()),
        script_safe(&view.stats_json()),
        basemap.map_or("null".to_string(), script_safe),
    );
    debug_assert!(MAP_PAGE.contains(SNAPSHOT_MARK));
    MAP_PAGE.replacen(SNAPSHOT_MARK, &snapshot, 1)
}

/// JSON text that is safe inside a `<script>` element: `</` can close it, so `<` is written
/// `\u003c` (the same string to a JSON parser).
fn script_safe(json: &str) -> String {
    json.replace('<', "\\u003c")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::view::ViewSettings;

    /// A track id with `</script>` in it cannot end the script: the page holds it escaped.
    #[test]
    fn data_cannot_close_the_script() {
        let view = LiveView::new(ViewSettings::default(), vec![], None, vec![]);
        let page = static_page(&view, "</script><b>x", None);
        assert!(page.contains("window.JMPP_SNAPSHOT"));
        assert!(!page.contains("</script><b>x"));
        assert_eq!(
            page.matches("</script>").count(),
            MAP_PAGE.matches("</script>").count()
        );
    }
}
