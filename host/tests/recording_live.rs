//! The live view: a Foxglove WebSocket client on loopback subscribes to a session's channels
//! and receives its camera frames and the tracked ball path while a rendered hole is played.
#![cfg(feature = "sim")]
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::sync::atomic::AtomicBool;
use std::sync::{mpsc, Arc};
use std::time::{Duration, Instant};

use foxglove::messages::{RawImage, SceneUpdate};
use foxglove::Decode;
use host::putt_log::PuttRecord;
use host::recording::{topics, RecordingLog, RecordingObserver, SessionRecording};
use host::session::{Quiet, SessionConfig};
use host::sim::rendered::RenderedSimRig;
use host::sim::{GreenPreset, SimConfig};
use tungstenite::client::IntoClientRequest;
use tungstenite::Message;

#[test]
fn a_loopback_client_subscribes_and_receives_frames_and_the_path() {
    let rec = Arc::new(
        SessionRecording::new()
            .unwrap()
            .serve("127.0.0.1:0")
            .unwrap(),
    );
    let port = rec.live_port().unwrap();
    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, _) = tungstenite::connect(req).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    }

    // The server advertises every channel; subscribe to the left camera and the scene.
    let mut ids: HashMap<String, u64> = HashMap::new();
    let start = Instant::now();
    while !(ids.contains_key(topics::LEFT_IMAGE) && ids.contains_key(topics::SCENE)) {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "advertised {ids:?}"
        );
        if let Message::Text(t) = ws.read().unwrap() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["op"] == "advertise" {
                for c in v["channels"].as_array().unwrap() {
                    ids.insert(
                        c["topic"].as_str().unwrap().to_string(),
                        c["id"].as_u64().unwrap(),
                    );
                }
            }
        }
    }
    let subscribe = serde_json::json!({
        "op": "subscribe",
        "subscriptions": [
            {"id": 1, "channelId": ids[topics::LEFT_IMAGE]},
            {"id": 2, "channelId": ids[topics::SCENE]},
        ],
    });
    ws.send(Message::Text(subscribe.to_string().into()))
        .unwrap();

    // Read on another thread while the hole is played here.
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        let (mut frames, mut paths) = (0usize, 0usize);
        while paths == 0 {
            let Ok(msg) = ws.read() else { break };
            let Message::Binary(b) = msg else { continue };
            // Message data: opcode 1, subscription id (u32 LE), log time (u64 LE), payload.
            if b.len() < 13 || b[0] != 1 {
                continue;
            }
            let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
            let payload = &b[13..];
            match sub {
                1 => {
                    let img = RawImage::decode(payload).unwrap();
                    assert_eq!(img.encoding, "mono8");
                    assert_eq!(img.data.len(), (img.width * img.height) as usize);
                    frames += 1;
                }
                2 => {
                    let u = SceneUpdate::decode(payload).unwrap();
                    paths += u.entities.iter().filter(|e| !e.lines.is_empty()).count();
                }
                _ => {}
            }
        }
        tx.send((frames, paths)).unwrap();
    });
    // Give the server a moment to take the subscription before the session starts.
    std::thread::sleep(Duration::from_millis(300));

    let sim = SimConfig::new(GreenPreset::Ideal);
    let mut rig =
        RenderedSimRig::with_cup_recording(&sim, 3, 150.0, 0.06, Some(rec.frame_sink())).unwrap();
    let mut records: Vec<PuttRecord> = Vec::new();
    let mut log = RecordingLog {
        log: &mut records,
        recording: &rec,
    };
    let mut observer = RecordingObserver {
        inner: &mut Quiet,
        recording: &rec,
    };
    let cfg = SessionConfig {
        tries: 1,
        ..SessionConfig::default()
    };
    rig.play(&cfg, 1, &mut log, &mut observer, &AtomicBool::new(false))
        .unwrap();
    let (frames, paths) = rx.recv_timeout(Duration::from_secs(20)).unwrap();
    reader.join().unwrap();
    assert_eq!(records.len(), 1);
    assert!(frames >= 4, "{frames} left frames received");
    assert_eq!(paths, 1, "the putt's path");
}
