//! Serve a view of two tracks on loopback and read `aircraft.json` back, as a host of the
//! engine would: `cargo run -p jmpp-serve --example serve_a_view`.

use jmpp_core::model::geodesy::Geodetic;
use jmpp_engine::event::{Estimate, EventBody, StateEvent, Stats, TrackName};
use jmpp_engine::Event;
use jmpp_serve::server::{Server, ServerSettings};
use jmpp_serve::view::{LiveView, ViewSettings};
use std::io::{Read, Write};
use std::sync::Arc;

fn main() -> std::io::Result<()> {
    let origin = Geodetic {
        lat: 52.3,
        lon: 4.76,
        alt: 0.0,
    };
    let view = LiveView::new(
        ViewSettings::default(),
        vec!["example".into()],
        Some(origin),
        Vec::new(),
    );
    let server = Server::start(ServerSettings::at("127.0.0.1:0".parse().unwrap()), view)?;
    println!("serving http://{}/", server.address());

    // Two states, as the engine would emit them: east 1 km at 50 m/s, north 2 km at 20 m/s.
    let mut cov = [[0.0; 6]; 6];
    for (i, row) in cov.iter_mut().enumerate() {
        row[i] = 4.0;
    }
    let events: Vec<Event> = [
        ("a", [1000.0, 0.0, 300.0, 50.0, 0.0, 0.0]),
        ("b", [0.0, 2000.0, 100.0, 0.0, 20.0, 0.0]),
    ]
    .into_iter()
    .enumerate()
    .map(|(seq, (track, mean))| Event {
        v: 1,
        seq: seq as u64,
        t: 10.0,
        body: EventBody::State(StateEvent {
            name: TrackName {
                source: Arc::from("example"),
                track: Arc::from(track),
            },
            observed: true,
            estimate: Estimate { mean, cov },
        }),
    })
    .collect();
    server.publish(&events, Some(&Stats::default()), None);

    let mut socket = std::net::TcpStream::connect(server.address())?;
    socket.write_all(
        b"GET /data/aircraft.json HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n",
    )?;
    let mut answer = String::new();
    socket.read_to_string(&mut answer)?;
    let body = answer.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    let doc: serde_json::Value = serde_json::from_str(body).expect("aircraft.json is JSON");
    for a in doc["aircraft"].as_array().into_iter().flatten() {
        println!(
            "{}: {:.5}°, {:.5}°, {} ft, {} kt, track {}°",
            a["hex"],
            a["lat"].as_f64().unwrap_or(f64::NAN),
            a["lon"].as_f64().unwrap_or(f64::NAN),
            a["alt_geom"],
            a["gs"],
            a["track"]
        );
    }
    server.stop();
    Ok(())
}
