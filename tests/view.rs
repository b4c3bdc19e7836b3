//! `paprsek view` in a real window: each test starts its own virtual X server (Xvfb), runs
//! the view on lavapipe with the validation layer (synchronization validation included),
//! and checks what reached the swapchain against `paprsek render` of the same scene.
//! Keys, mouse and resizes come from xdotool. `.ci/setup` installs both.

mod common;

use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use common::{arg, paprsek, stderr};
use paprsek::compare::{compare, compare_floats};
use paprsek::Image;

/// The bounds a screenshot is held to against the frame it shows (8-bit, through the
/// window's format): FLIP's mean and 99th percentile.
const FLIP_MEAN: f32 = 0.01;
const FLIP_P99: f32 = 0.1;
/// Longest wait for one thing the view should do (lavapipe frames under validation, on a
/// busy machine, take a few hundred milliseconds each).
const PATIENCE: Duration = Duration::from_secs(120);

/// A virtual X server on a display number it picked itself; killed on drop.
struct Xvfb {
    child: Child,
    display: String,
}

impl Xvfb {
    fn start() -> Xvfb {
        let mut fds = [0; 2];
        // SAFETY: a plain pipe; the write end is inherited by Xvfb (no CLOEXEC).
        assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0, "pipe");
        let child = Command::new("Xvfb")
            .args([
                "-displayfd",
                &fds[1].to_string(),
                "-screen",
                "0",
                "640x480x24",
            ])
            .args(["-nolisten", "tcp"])
            // No auto-repeat: on loaded cores a key's release can reach the server after
            // the repeat delay, and one press of Down became two (depth 4 to 2).
            .arg("-r")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| {
                panic!("the view tests need Xvfb (`sudo apt-get install xvfb`, or .ci/setup): {e}")
            });
        // SAFETY: our copy of the write end, closed so that the read sees Xvfb's end only.
        unsafe { libc::close(fds[1]) };
        // SAFETY: the read end is ours alone from here on.
        let mut pipe = unsafe { <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(fds[0]) };
        let mut number = String::new();
        let mut byte = [0u8; 1];
        while pipe.read(&mut byte).unwrap_or(0) == 1 && byte[0] != b'\n' {
            number.push(byte[0] as char);
        }
        assert!(
            !number.is_empty(),
            "Xvfb did not say which display it opened"
        );
        Xvfb {
            child,
            display: format!(":{}", number.trim()),
        }
    }
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A running `paprsek view` and the lines of its stderr.
struct View {
    child: Child,
    lines: Receiver<String>,
    log: Vec<String>,
    display: String,
}

impl View {
    fn start(x: &Xvfb, folder: &Path, args: &[&str]) -> View {
        View::start_with(x, folder, args, &[])
    }

    /// As `start`, with more environment variables.
    fn start_with(x: &Xvfb, folder: &Path, args: &[&str], env: &[(&str, &str)]) -> View {
        let mut child = Command::new(env!("CARGO_BIN_EXE_paprsek"))
            .arg("view")
            .args(args)
            .current_dir(folder)
            .env("DISPLAY", &x.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("PAPRSEK_VALIDATION", "1")
            .envs(env.iter().copied())
            .stderr(Stdio::piped())
            .spawn()
            .expect("paprsek runs");
        let (send, lines) = channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        View {
            child,
            lines,
            log: Vec::new(),
            display: x.display.clone(),
        }
    }

    /// The first line from now on that `wanted` accepts; fails the test after PATIENCE.
    #[track_caller]
    fn wait_for(&mut self, what: &str, wanted: impl Fn(&str) -> bool) -> String {
        let end = Instant::now() + PATIENCE;
        loop {
            let left = end.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    self.log.push(line.clone());
                    if wanted(&line) {
                        return line;
                    }
                }
                Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => {
                    let status = self.child.try_wait();
                    panic!(
                        "the view never printed {what} (status {status:?}); it said:\n{}",
                        self.log.join("\n")
                    )
                }
            }
        }
    }

    /// Waits for the `n`th presented frame and returns its line.
    #[track_caller]
    fn frame(&mut self, n: u64) -> String {
        let prefix = format!("paprsek view: frame {n} presented: ");
        self.wait_for(&format!("frame {n}"), |l| l.starts_with(&prefix))
    }

    /// The next presented frame whose line `wanted` accepts. A window system may ask for
    /// presents of its own (an expose, a resize told twice), so a test that acts waits for
    /// the frame its act makes rather than for a frame's number.
    #[track_caller]
    fn frame_where(&mut self, what: &str, wanted: impl Fn(&str) -> bool) -> String {
        self.wait_for(what, |l| l.starts_with("paprsek view: frame ") && wanted(l))
    }

    /// The first frame presented that was rendered after render `r`.
    #[track_caller]
    fn rendered_after(&mut self, r: u64, what: &str) -> String {
        self.frame_where(what, |l| render_number(l) > r)
    }

    /// Lines that arrive within `time`, without waiting for any in particular.
    fn lines_within(&mut self, time: Duration) -> Vec<String> {
        let end = Instant::now() + time;
        let mut out = Vec::new();
        while let Ok(line) = self
            .lines
            .recv_timeout(end.saturating_duration_since(Instant::now()))
        {
            self.log.push(line.clone());
            out.push(line);
        }
        out
    }

    fn xdotool(&self, args: &[&str]) {
        let out = Command::new("xdotool")
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .unwrap_or_else(|e| {
                panic!("the view tests need xdotool (`sudo apt-get install xdotool`, or .ci/setup): {e}")
            });
        assert!(out.status.success(), "xdotool {args:?}: {}", stderr(&out));
    }

    /// The window's title once `wanted` accepts it (the X server may see it a moment after
    /// the view's line on stderr); fails the test after a few seconds.
    #[track_caller]
    fn title(&self, wanted: impl Fn(&str) -> bool) -> String {
        let end = Instant::now() + Duration::from_secs(10);
        loop {
            let out = Command::new("xdotool")
                .args(["search", "--name", "paprsek view", "getwindowname"])
                .env("DISPLAY", &self.display)
                .output()
                .expect("the view tests need xdotool (.ci/setup)");
            let title = String::from_utf8(out.stdout).unwrap().trim().to_owned();
            if wanted(&title) {
                return title;
            }
            assert!(Instant::now() < end, "the title stayed `{title}`");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Ends the view as Ctrl-C does, and waits for it: it must exit cleanly.
    #[track_caller]
    fn stop(self) -> Vec<String> {
        // SAFETY: signalling our own child process.
        unsafe { libc::kill(self.child.id() as i32, libc::SIGTERM) };
        self.finish()
    }

    /// Waits for the view to end by itself; it must exit cleanly.
    #[track_caller]
    fn finish(mut self) -> Vec<String> {
        let end = Instant::now() + PATIENCE;
        let status = loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                break status;
            }
            assert!(
                Instant::now() < end,
                "the view did not end:\n{}",
                self.log.join("\n")
            );
            std::thread::sleep(Duration::from_millis(20));
        };
        self.log.extend(self.lines.iter());
        assert!(
            status.success(),
            "the view failed ({status}):\n{}",
            self.log.join("\n")
        );
        assert!(
            !self.log.iter().any(|l| l.contains("validation")),
            "validation messages:\n{}",
            self.log.join("\n")
        );
        self.log
    }
}

/// A folder with the knot scene and its mesh, to change at will.
fn knot_folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
    for name in ["knot.txt", "knot.obj"] {
        std::fs::copy(scenes.join(name), dir.path().join(name)).unwrap();
    }
    dir
}

/// A view of the knot scene in a folder of its own, 160 pixels wide, rendering on change,
/// a line per frame, its screenshot to be `shot.png` there.
fn knot_view() -> (Xvfb, tempfile::TempDir, View) {
    let x = Xvfb::start();
    let dir = knot_folder();
    let shot = dir.path().join("shot.png");
    let view = View::start(
        &x,
        dir.path(),
        &[
            "knot.txt",
            "--width",
            "160",
            "--verbose",
            "--screenshot",
            arg(&shot),
        ],
    );
    (x, dir, view)
}

/// `paprsek render` of `scene` at `size` and `depth` (None: the file's), to `output`.
fn render(scene: &Path, size: (u32, u32), depth: Option<u32>, output: &Path) -> Image {
    let (w, h) = (size.0.to_string(), size.1.to_string());
    let mut args = vec![
        "render",
        arg(scene),
        "--width",
        &w,
        "--height",
        &h,
        "-o",
        arg(output),
    ];
    let d = depth.map(|d| d.to_string());
    if let Some(d) = &d {
        args.extend(["--depth", d]);
    }
    let out = paprsek(&args);
    assert!(out.status.success(), "render: {}", stderr(&out));
    Image::load(output).unwrap()
}

/// The screenshot against `render`'s PNG: within the golden bounds, and in fact equal
/// (both quantize the same float32 frame the same way).
#[track_caller]
fn assert_same_frame(shown: &Image, rendered: &Image) {
    let c = compare(rendered, shown, 0).unwrap();
    assert!(
        c.flip_mean <= FLIP_MEAN && c.flip_p99 <= FLIP_P99 && c.non_finite == (0, 0),
        "the window showed another picture: FLIP mean {}, 99th percentile {}",
        c.flip_mean,
        c.flip_p99
    );
    assert_eq!(
        c.max_difference_8bit, 0,
        "the window's bytes differ from render's PNG"
    );
}

/// The count of frames rendered, which ends a presented frame's line.
fn render_number(line: &str) -> u64 {
    line.rsplit(" · render ")
        .next()
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no render count in {line:?}"))
}

fn frame_size(line: &str) -> &str {
    line.split("presented: ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn the_screenshot_read_back_from_the_swapchain_is_the_rendered_frame() {
    let x = Xvfb::start();
    let dir = knot_folder();
    let shot = dir.path().join("shot.png");
    let view = View::start(
        &x,
        dir.path(),
        &[
            "knot.txt",
            "--width",
            "160",
            "--height",
            "120",
            "--frames",
            "3",
            "--verbose",
            "--screenshot",
            arg(&shot),
        ],
    );
    let log = view.finish();
    let frames: Vec<_> = log.iter().filter(|l| l.contains(" presented: ")).collect();
    assert_eq!(frames.len(), 3, "{log:?}");
    assert!(
        frames.iter().all(|l| frame_size(l) == "160x120"),
        "{frames:?}"
    );
    let shown = Image::load(&shot).unwrap();
    assert_eq!((shown.width, shown.height), (160, 120));
    let rendered = render(
        &dir.path().join("knot.txt"),
        (160, 120),
        None,
        &dir.path().join("render.png"),
    );
    assert_same_frame(&shown, &rendered);
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn a_failed_present_is_said_and_the_frame_shown_on_a_new_swapchain() {
    // The first present fails (simulated): the swapchain keeps its semaphores sound, is
    // made again, and the same frame is shown on it, with validation and its
    // synchronization validation on; three frames later the view ends as asked.
    let x = Xvfb::start();
    let dir = knot_folder();
    let view = View::start_with(
        &x,
        dir.path(),
        &[
            "knot.txt",
            "--width",
            "160",
            "--height",
            "120",
            "--frames",
            "3",
            "--verbose",
        ],
        &[("PAPRSEK_FAULT", "present-fails")],
    );
    let log = view.finish();
    let failed = log
        .iter()
        .position(|l| l.contains("(simulated") && l.contains("showing the frame again"))
        .unwrap_or_else(|| panic!("no failed present was said:\n{}", log.join("\n")));
    let shown = log
        .iter()
        .position(|l| l.starts_with("paprsek view: frame 3 presented: "))
        .unwrap_or_else(|| panic!("no third frame:\n{}", log.join("\n")));
    assert!(failed < shown, "{}", log.join("\n"));
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn saving_the_scene_shows_it_and_a_broken_file_keeps_the_last_frame() {
    let (_x, dir, mut view) = knot_view();
    let scene = dir.path().join("knot.txt");
    let shot = dir.path().join("shot.png");
    let first = std::fs::read_to_string(&scene).unwrap();
    let shown_first = view.frame(1);

    // Nothing changes: the view sleeps, rendering nothing and spinning no loop.
    let cpu = |pid: u32| -> f64 {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
        let fields: Vec<&str> = stat
            .rsplit(')')
            .next()
            .unwrap()
            .split_whitespace()
            .collect();
        // utime and stime, in clock ticks (fields 14 and 15 of the whole line).
        let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
        // SAFETY: a plain query.
        ticks / unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64
    };
    let before = cpu(view.child.id());
    let quiet = view.lines_within(Duration::from_secs(2));
    let used = cpu(view.child.id()) - before;
    assert!(quiet.is_empty(), "frames while nothing changed: {quiet:?}");
    assert!(used < 0.5, "the idle view used {used} s of CPU in 2 s");

    // A file that no longer parses: the error, with its place, and no new frame.
    std::fs::write(&scene, format!("{first}<Sphere>\n  radius: two\n<end>\n")).unwrap();
    let error = view.wait_for("the parse error", |l| l.contains("knot.txt:"));
    let place = format!(":{}:11:", first.lines().count() + 2);
    assert!(error.contains(&place), "{error} (expected {place})");
    view.wait_for("that the last frame stays", |l| {
        l.contains("last good frame stays")
    });
    let after_error = view.lines_within(Duration::from_millis(500));
    assert!(
        !after_error.iter().any(|l| l.contains(" presented: ")),
        "{after_error:?}"
    );
    // The title says what is wrong.
    view.title(|t| t.contains("ERROR: knot.txt:") && t.contains(&place));

    // Fixed, and changed: the new scene is shown.
    let second = first.replace("field of view: 50", "field of view: 30");
    assert_ne!(first, second);
    std::fs::write(&scene, &second).unwrap();
    view.wait_for("the reload", |l| {
        l.contains("reloaded") && l.contains("(fixed)")
    });
    view.rendered_after(render_number(&shown_first), "the fixed scene's frame");
    view.stop();

    let shown = Image::load(&shot).unwrap();
    let size = (shown.width, shown.height);
    assert_eq!(size, (160, 120));
    let now = render(&scene, size, None, &dir.path().join("now.png"));
    assert_same_frame(&shown, &now);
    std::fs::write(&scene, &first).unwrap();
    let before = render(&scene, size, None, &dir.path().join("before.png"));
    let c = compare(&before, &shown, 2).unwrap();
    assert!(c.over_tolerance() > 100, "the old scene was still shown");
}

#[test]
#[cfg_attr(paprsek_no_gpu, ignore = "PAPRSEK_NO_GPU=1")]
fn resizes_keys_and_the_mouse_render_again_and_the_camera_is_written_back() {
    let (_x, dir, mut view) = knot_view();
    let scene = dir.path().join("knot.txt");
    let shot = dir.path().join("shot.png");
    let first = std::fs::read_to_string(&scene).unwrap();
    assert_eq!(frame_size(&view.frame(1)), "160x120");
    let window = |v: &View| {
        let out = Command::new("xdotool")
            .args(["search", "--name", "paprsek view"])
            .env("DISPLAY", &v.display)
            .output()
            .expect("the view tests need xdotool (.ci/setup)");
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_owned()
    };
    let id = window(&view);

    view.xdotool(&["windowsize", &id, "200", "150"]);
    view.frame_where("a frame at the new size", |l| frame_size(l) == "200x150");

    // Keys go to the focused window (xdotool's synthetic events to others are ignored).
    view.xdotool(&["windowfocus", "--sync", &id]);
    view.xdotool(&["key", "Down"]);
    let deeper = view.frame_where("a frame at depth 3", |l| l.contains(" · depth 3 · "));
    assert_eq!(frame_size(&deeper), "200x150", "{deeper}");
    // The title: the scene, size, settings and the GPU's frame time.
    view.title(|t| {
        t.starts_with("paprsek view — knot.txt — 200x150 · depth 3 · auto: ")
            && t.contains(" · f32 · 1 spp · bvh — ")
            && t.ends_with(" ms GPU")
    });

    // Drag to orbit: a frame rendered from a new place.
    view.xdotool(&["mousemove", "--window", &id, "50", "50", "mousedown", "1"]);
    view.xdotool(&["mousemove", "--window", &id, "110", "70", "mouseup", "1"]);
    let orbited = view.rendered_after(render_number(&deeper), "the orbit's frame");

    // The frame as files, and the camera into the scene file, which is then read again.
    view.xdotool(&["key", "w"]);
    view.wait_for("the frame written", |l| {
        l.contains("wrote knot-1.png and knot-1.exr")
    });
    view.xdotool(&["key", "c"]);
    view.wait_for("the camera written", |l| {
        l.contains("wrote the camera into")
    });
    view.wait_for("the reload", |l| l.contains("reloaded"));
    view.rendered_after(render_number(&orbited), "the reloaded scene's frame");
    view.stop();

    let written = std::fs::read_to_string(&scene).unwrap();
    assert_ne!(written, first, "the camera block was rewritten");
    assert!(
        written.contains("look at:"),
        "the look-at form is kept:\n{written}"
    );
    let strip = |t: &str| -> String {
        let start = t.find("<Camera>").unwrap();
        let end = start + t[start..].find("<end>").unwrap();
        format!("{}{}", &t[..start], &t[end..])
    };
    assert_eq!(
        strip(&written),
        strip(&first),
        "only the camera block changed"
    );

    // The last frame presented is the rewritten file's, at the window's size and depth.
    let shown = Image::load(&shot).unwrap();
    assert_eq!((shown.width, shown.height), (200, 150));
    let rendered = render(&scene, (200, 150), Some(3), &dir.path().join("render.png"));
    assert_same_frame(&shown, &rendered);
    let png = Image::load(&dir.path().join("knot-1.png")).unwrap();
    let first_camera = {
        std::fs::write(dir.path().join("first.txt"), &first).unwrap();
        render(
            &dir.path().join("first.txt"),
            (200, 150),
            Some(3),
            &dir.path().join("first.png"),
        )
    };
    assert!(
        compare(&first_camera, &png, 2).unwrap().over_tolerance() > 100,
        "the orbit moved the camera"
    );
    // The written frame is the orbited one: the EXR holds render's linear values exactly.
    let exr = Image::load(&dir.path().join("knot-1.exr")).unwrap();
    let linear = render(&scene, (200, 150), Some(3), &dir.path().join("render.exr"));
    // The rewritten camera is rounded to 6 decimals, which moves every ray a little: the
    // linear values agree to the GPU tests' tolerance, and the 8-bit ones exactly.
    let c = compare_floats(&linear, &exr, common::GPU_TOLERANCE).unwrap();
    assert!(
        c.outlier_fraction() <= common::MAX_OUTLIERS && c.non_finite == (0, 0),
        "{} of {} pixels differ",
        c.outliers,
        c.pixels
    );
    assert_eq!(
        compare(&png, &exr, 0).unwrap().max_difference_8bit,
        0,
        "the PNG is the EXR"
    );
}

#[test]
fn without_a_display_the_view_says_so_and_exits_1() {
    let dir = knot_folder();
    let out = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(["view", "knot.txt"])
        .current_dir(dir.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env_remove("WAYLAND_SOCKET")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let message = stderr(&out);
    assert!(message.contains("no display"), "{message}");
    assert!(message.contains("xvfb-run"), "{message}");
    // A bad scene is bad input, found before any window is looked for.
    std::fs::write(dir.path().join("bad.txt"), "scene file version 9\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_paprsek"))
        .args(["view", "bad.txt"])
        .current_dir(dir.path())
        .env_remove("DISPLAY")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("bad.txt:1:"), "{}", stderr(&out));
}

#[test]
fn the_binary_links_no_window_system_library() {
    // winit opens X11 or Wayland with dlopen when a window opens: `render` and the rest
    // run where neither is installed.
    let out = Command::new("readelf")
        .args(["--dynamic", env!("CARGO_BIN_EXE_paprsek")])
        .output()
        .expect("readelf (binutils) runs");
    assert!(out.status.success());
    let dynamic = String::from_utf8_lossy(&out.stdout);
    let needed: Vec<&str> = dynamic.lines().filter(|l| l.contains("(NEEDED)")).collect();
    assert!(!needed.is_empty(), "{dynamic}");
    for library in [
        "libX11",
        "libxcb",
        "libwayland",
        "libxkbcommon",
        "libvulkan",
    ] {
        assert!(
            !needed.iter().any(|l| l.contains(library)),
            "the binary needs {library}: {needed:?}"
        );
    }
}
