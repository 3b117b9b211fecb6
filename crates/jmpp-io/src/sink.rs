//! Event sinks: where a stream of results goes, one event at a time ([`EventSink`]). Two
//! kinds: [`JsonLines`] (one JSON document a line, any serialisable event) and CSV writers
//! for one event kind each ([`SegmentCsv`] for the online classifier's segment events).

use crate::csv_text::report_field;
use jmpp_core::model::mobility::MotionProfile;
use std::io::{self, Write};

/// One closed segment of one track with its classes: the engine's `profile` and `class`
/// events of that segment together, as `jmpp profile --online` reports them.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SegmentEvent {
    /// Time of the row that closed the segment (s).
    pub t: f64,
    /// The input file.
    pub file: String,
    /// The track.
    pub track_id: String,
    /// The segment's index within its track (1-based).
    pub segment: usize,
    /// The running profile after eq. (9), once every channel has had a fit.
    pub profile: Option<MotionProfile>,
    /// The most probable class under `posterior` (`None` before the heading channel has a
    /// segment of at least 10 samples).
    pub class: Option<String>,
    /// The class-marginal posterior of the heading changes so far, per class of the library
    /// (empty when `class` is `None`).
    pub posterior: Vec<f64>,
    /// `P(c | Θ̂^(s))` by eqs. (7)–(8) on the running profile's heading channel (empty without
    /// a profile).
    pub posterior_profile: Vec<f64>,
}

/// Where events go.
pub trait EventSink<E: ?Sized> {
    /// Write one event.
    fn send(&mut self, event: &E) -> io::Result<()>;
    /// Flush what is buffered; the sink is complete after it.
    fn finish(&mut self) -> io::Result<()>;
}

/// One JSON document per line (JSON Lines).
pub struct JsonLines<W: Write> {
    out: io::BufWriter<W>,
}

impl<W: Write> JsonLines<W> {
    /// Lines into `out`.
    pub fn new(out: W) -> Self {
        JsonLines {
            out: io::BufWriter::new(out),
        }
    }
}

impl<E: serde::Serialize + ?Sized, W: Write> EventSink<E> for JsonLines<W> {
    fn send(&mut self, event: &E) -> io::Result<()> {
        serde_json::to_writer(&mut self.out, event)?;
        self.out.write_all(b"\n")
    }
    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// The online classifier's segment events as CSV: `t,file,track_id,segment,class`, the
/// posterior per class (`p[NAME]`), the profile posterior per class (`p_profile[NAME]`), and
/// the running profile per channel. Numbers in shortest round-trip form.
pub struct SegmentCsv<W: Write> {
    out: io::BufWriter<W>,
    classes: usize,
}

impl<W: Write> SegmentCsv<W> {
    /// A CSV of segment events under the classes `names`, header written.
    pub fn new(out: W, names: &[String]) -> io::Result<Self> {
        let mut out = io::BufWriter::new(out);
        write!(out, "t,file,track_id,segment,class")?;
        for n in names {
            write!(out, ",{}", report_field(&format!("p[{n}]")))?;
        }
        for n in names {
            write!(out, ",{}", report_field(&format!("p_profile[{n}]")))?;
        }
        for ch in ["speed", "heading", "vertical"] {
            write!(out, ",{ch}_rate,{ch}_mean,{ch}_variance")?;
        }
        writeln!(out)?;
        Ok(SegmentCsv {
            out,
            classes: names.len(),
        })
    }
}

impl<W: Write> SegmentCsv<W> {
    /// Flush, and give back the writer.
    pub fn into_inner(self) -> io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

impl<W: Write> EventSink<SegmentEvent> for SegmentCsv<W> {
    fn send(&mut self, e: &SegmentEvent) -> io::Result<()> {
        let out = &mut self.out;
        write!(
            out,
            "{:?},{},{},{},{}",
            e.t,
            report_field(&e.file),
            report_field(&e.track_id),
            e.segment,
            report_field(e.class.as_deref().unwrap_or(""))
        )?;
        for post in [&e.posterior, &e.posterior_profile] {
            if post.is_empty() {
                write!(out, "{}", ",".repeat(self.classes))?;
            }
            for p in post {
                write!(out, ",{p:?}")?;
            }
        }
        match &e.profile {
            Some(p) => {
                for c in [p.speed, p.heading, p.vertical] {
                    write!(out, ",{:?},{:?},{:?}", c.rate, c.mean, c.variance)?;
                }
            }
            None => write!(out, "{}", ",".repeat(9))?,
        }
        writeln!(out)
    }
    fn finish(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_lines_writes_one_document_a_line() {
        let mut buf = Vec::new();
        {
            let mut sink = JsonLines::new(&mut buf);
            sink.send(&serde_json::json!({"a": 1})).unwrap();
            sink.send(&[1.5, 2.0]).unwrap();
            EventSink::<[f64; 2]>::finish(&mut sink).unwrap();
        }
        assert_eq!(String::from_utf8(buf).unwrap(), "{\"a\":1}\n[1.5,2.0]\n");
    }
}
