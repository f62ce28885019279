//! The cameras on a local Unix socket, for a host in another process.
//!
//! The bytes are `protocol::camera_socket`'s (SPEC.md, "Camera socket").
//!
//! Each request returns that camera's first frame strictly after both the world's current time
//! and the previous frame this connection received from it, so a client that asks repeatedly
//! gets consecutive frames. A malformed request gets an error reply and the connection is
//! closed. Any number of clients may connect; each connection has its own thread.

use std::io::{Read, Write};
use std::os::unix::fs::FileTypeExt;
use std::os::unix::fs::MetadataExt;
use std::os::unix::net::{UnixListener, UnixStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use protocol::camera_socket::{self as wire, FrameFields, ReplyKind, Request, FRAME_HEADER_LEN};

use super::camera::Side;
use super::render::{Frame, Renderer};
use super::World;

/// Something that can produce a camera's next frame after a given world time, waiting for the
/// world to get there.
pub trait FrameSource: Send + Sync {
    fn frame_after(&self, side: Side, after_us: u64) -> Result<Frame, String>;

    /// Put a ball at rest in front of the putter (between tries of a hole).
    fn place_ball_at_address(&self) -> Result<(), String> {
        Err("this camera server cannot place balls".into())
    }
}

/// A world shared with the loop that runs it (the `firmware-sim` binary's serving loop), plus
/// a renderer. `frame_after` waits in wall time until the world's clock reaches the frame time,
/// then renders the world as it is.
#[derive(Debug)]
pub struct SharedWorldCameras {
    world: Arc<Mutex<World>>,
    renderer: Mutex<Renderer>,
    poll: Duration,
}

impl SharedWorldCameras {
    pub fn new(world: Arc<Mutex<World>>) -> Self {
        let renderer = {
            let w = world.lock().unwrap_or_else(PoisonError::into_inner);
            // This process serves one client's frames in real time and runs nothing else
            // heavy: it gives the renderer up to 4 of the machine's threads.
            let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
            Renderer::new(&w).with_threads(threads)
        };
        SharedWorldCameras {
            world,
            renderer: Mutex::new(renderer),
            poll: Duration::from_micros(500),
        }
    }
}

impl FrameSource for SharedWorldCameras {
    fn place_ball_at_address(&self) -> Result<(), String> {
        self.world
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .place_ball_at_address();
        Ok(())
    }

    fn frame_after(&self, side: Side, after_us: u64) -> Result<Frame, String> {
        // The scene is taken by the loop that advances the world, at the tick that reaches
        // the frame's time: a thread scheduled late (a loaded host) still draws the world as it
        // was at the frame's time, not as it is when the thread runs.
        let ticket = {
            let mut w = self.world.lock().unwrap_or_else(PoisonError::into_inner);
            let t = w
                .config()
                .cameras
                .frame_time_after(side, after_us.max(w.now_us()));
            w.expose_at(t)
        };
        loop {
            let taken = {
                let mut w = self.world.lock().unwrap_or_else(PoisonError::into_inner);
                match w.take_exposure(ticket) {
                    Some(taken) => Some(taken),
                    None if w.holds_exposure(ticket) => None,
                    None => return Err("the world dropped this frame's exposure".into()),
                }
            };
            if let Some((scene, t)) = taken {
                // Drawn without holding the world: the firmware keeps running meanwhile.
                let mut r = self.renderer.lock().unwrap_or_else(PoisonError::into_inner);
                return Ok(r.render_scene(&scene, side, t));
            }
            std::thread::sleep(self.poll);
        }
    }
}

/// A running camera server. Dropping it stops accepting and removes the socket file.
#[derive(Debug)]
pub struct CameraServer {
    path: PathBuf,
    /// The socket file's (device, inode): on drop it is removed only if it is still ours.
    file_id: Option<(u64, u64)>,
    stop: Arc<AtomicBool>,
    accept: Option<JoinHandle<()>>,
}

impl CameraServer {
    /// Bind `path` (replacing a stale socket file) and serve `source` on it.
    pub fn bind(path: &Path, source: Arc<dyn FrameSource>) -> std::io::Result<CameraServer> {
        // Only a socket is replaced: anything else at the path is not ours to delete.
        match std::fs::symlink_metadata(path) {
            Ok(m) if m.file_type().is_socket() => std::fs::remove_file(path)?,
            Ok(_) => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::AlreadyExists,
                    format!(
                        "{} exists and is not a socket; refusing to replace it",
                        path.display()
                    ),
                ))
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e),
        }
        let listener = UnixListener::bind(path)?;
        let file_id = std::fs::symlink_metadata(path)
            .ok()
            .map(|m| (m.dev(), m.ino()));
        listener.set_nonblocking(true)?;
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = stop.clone();
        let accept = std::thread::Builder::new()
            .name("camera-socket".into())
            .spawn(move || {
                while !stop2.load(Ordering::Relaxed) {
                    match listener.accept() {
                        Ok((stream, _)) => {
                            let src = source.clone();
                            let _ = std::thread::Builder::new()
                                .name("camera-client".into())
                                .spawn(move || serve_client(stream, src.as_ref()));
                        }
                        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                            std::thread::sleep(Duration::from_millis(5));
                        }
                        Err(_) => std::thread::sleep(Duration::from_millis(5)),
                    }
                }
            })?;
        Ok(CameraServer {
            path: path.to_path_buf(),
            file_id,
            stop,
            accept: Some(accept),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for CameraServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.accept.take() {
            let _ = h.join();
        }
        // Another server may have been bound at the same path since (the file replaced):
        // leave its socket alone.
        let still_ours = std::fs::symlink_metadata(&self.path)
            .ok()
            .map(|m| (m.dev(), m.ino()))
            == self.file_id;
        if still_ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// Encode a frame reply.
pub fn encode_frame(f: &Frame) -> Vec<u8> {
    let fields = FrameFields {
        side: f.side,
        width: f.width,
        height: f.height,
        t_us: f.t_us,
    };
    let mut out = Vec::with_capacity(FRAME_HEADER_LEN + f.pixels.len());
    out.extend_from_slice(&fields.encode_header());
    out.extend_from_slice(&f.pixels);
    out
}

/// Encode an error reply.
pub fn encode_error(msg: &str) -> Vec<u8> {
    let (head, bytes) = wire::error_header(msg);
    let mut out = head.to_vec();
    out.extend_from_slice(bytes);
    out
}

fn serve_client(mut stream: UnixStream, source: &dyn FrameSource) {
    let _ = stream.set_nonblocking(false);
    let mut last = [0u64; 2];
    let mut req = [0u8; wire::REQUEST_LEN];
    loop {
        if stream.read_exact(&mut req).is_err() {
            return;
        }
        let side = match Request::decode(req) {
            Ok(Request::Frame(side)) => side,
            Ok(Request::PlaceBall) => {
                let reply = match source.place_ball_at_address() {
                    Ok(()) => ReplyKind::Ok.head().to_vec(),
                    Err(e) => encode_error(&e),
                };
                if stream.write_all(&reply).is_err() {
                    return;
                }
                continue;
            }
            Err(e) => {
                let _ = stream.write_all(&encode_error(&e.to_string()));
                return;
            }
        };
        let reply = match source.frame_after(side, last[side.index()]) {
            Ok(f) => {
                last[side.index()] = f.t_us;
                encode_frame(&f)
            }
            Err(e) => encode_error(&e),
        };
        if stream.write_all(&reply).is_err() {
            return;
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::world::WorldConfig;

    #[test]
    fn a_stopped_server_leaves_a_newer_servers_socket_alone() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.sock");
        let world = || {
            let w = World::new(WorldConfig::default()).unwrap();
            Arc::new(SharedWorldCameras::new(Arc::new(Mutex::new(w))))
        };
        let old = CameraServer::bind(&path, world()).unwrap();
        let new = CameraServer::bind(&path, world()).unwrap();
        drop(old);
        assert!(path.exists(), "the newer server's socket was removed");
        UnixStream::connect(&path).unwrap();
        drop(new);
        assert!(!path.exists());
    }

    #[test]
    fn a_regular_file_at_the_socket_path_is_refused_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("notes.txt");
        std::fs::write(&path, "keep me").unwrap();
        let w = World::new(WorldConfig::default()).unwrap();
        let source = Arc::new(SharedWorldCameras::new(Arc::new(Mutex::new(w))));
        let err = CameraServer::bind(&path, source).err().unwrap();
        assert!(err.to_string().contains("not a socket"), "{err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep me");
    }

    /// A frame asked for while the loop that advances the world runs on in a burst (the
    /// camera's thread not scheduled meanwhile) shows the ball where it was at the frame's
    /// time: pixel for pixel the frame of a twin world stopped at that time.
    #[test]
    fn a_frame_shows_the_world_at_its_time_however_late_its_thread_runs() {
        let mut w = World::new(WorldConfig::default()).unwrap();
        // Three metres out in front of the robot (its +Y), in both cameras' view, rolling
        // away.
        let at = w.robot_to_world([0.0, 3_000.0, 0.0]);
        let on = w.robot_to_world([0.0, 4_000.0, 0.0]);
        w.place_ball(at[0], at[1]).unwrap();
        w.roll_ball(1_500.0, (on[1] - at[1]).atan2(on[0] - at[0]));
        let twin = w.clone();
        let shared = Arc::new(Mutex::new(w));
        let cams = Arc::new(SharedWorldCameras::new(shared.clone()));
        let asking = {
            let cams = cams.clone();
            std::thread::spawn(move || cams.frame_after(Side::Left, 0))
        };
        while !shared.lock().unwrap().holds_exposure(0) {
            std::thread::sleep(Duration::from_millis(1));
        }
        {
            // 300 ms of 1 ms ticks under one hold of the lock: the ball rolls ~40 cm on.
            let mut w = shared.lock().unwrap();
            for _ in 0..300 {
                w.advance_by(1_000);
            }
        }
        let frame = asking.join().unwrap().unwrap();
        let mut twin = twin;
        while twin.now_us() < frame.t_us {
            twin.advance_by(1_000);
        }
        let late = shared.lock().unwrap().now_us();
        assert!(late >= frame.t_us + 250_000, "{late} {}", frame.t_us);
        let mut r = Renderer::new(&twin);
        let expected = r.render_stamped(&twin, Side::Left, frame.t_us);
        assert!(
            expected.pixels == frame.pixels,
            "the frame is not its time's"
        );
        let world = shared.lock().unwrap();
        let (a, b) = (
            twin.ball_world_mm().unwrap(),
            world.ball_world_mm().unwrap(),
        );
        assert!(
            (a[0] - b[0]).hypot(a[1] - b[1]) > 200.0,
            "the ball did not roll on in the burst: {a:?} {b:?}"
        );
        let now = Renderer::new(&twin).render_stamped(&world, Side::Left, frame.t_us);
        assert!(now.pixels != frame.pixels, "the ball is not in the frame");
    }
}
