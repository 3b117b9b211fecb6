//! Text fields in the CSV files jmpp writes. [`csv_field`] quotes a field as RFC 4180 asks
//! (a field holding a comma, a double quote or a line break is enclosed in double quotes, its
//! quotes doubled), so that jmpp and every CSV reader read back the same text.
//! [`report_field`] also neutralises what a spreadsheet would run as a formula: a field that
//! begins with `=`, `+`, `@`, a tab or a carriage return, or with `-` when it is not a number,
//! gets a leading `'` (OWASP's advice for CSV injection), then is quoted like any field.
//! Reports (states, predictions, profiles, classes) use `report_field`; the observations CSV,
//! which jmpp reads back, uses `csv_field`.

use std::borrow::Cow;

/// `s` as one RFC 4180 field.
pub fn csv_field(s: &str) -> Cow<'_, str> {
    if s.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(s)
    }
}

/// `s` as one RFC 4180 field that a spreadsheet shows as text.
pub fn report_field(s: &str) -> Cow<'_, str> {
    let formula = match s.as_bytes().first() {
        Some(b'=' | b'+' | b'@' | b'\t' | b'\r') => true,
        Some(b'-') => s.parse::<f64>().is_err(),
        _ => false,
    };
    if formula {
        Cow::Owned(csv_field(&format!("'{s}")).into_owned())
    } else {
        csv_field(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quotes_and_neutralises() {
        assert_eq!(csv_field("abc"), "abc");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(
            report_field("=HYPERLINK(\"x\")"),
            "\"'=HYPERLINK(\"\"x\"\")\""
        );
        assert_eq!(report_field("+1"), "'+1");
        assert_eq!(report_field("-5"), "-5");
        assert_eq!(report_field("-x"), "'-x");
        assert_eq!(report_field("@a,b"), "\"'@a,b\"");
        assert_eq!(report_field("4ca7b1"), "4ca7b1");
    }

    /// What `csv_field` writes, the csv crate reads back as the same text.
    #[test]
    fn round_trips_through_a_csv_reader() {
        for s in ["a,b", "q\"uote", "line\nbreak", "plain", "=1+1"] {
            let line = format!("{},x\n", csv_field(s));
            let mut r = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(line.as_bytes());
            let rec = r.records().next().unwrap().unwrap();
            assert_eq!(&rec[0], s);
        }
    }
}
