//! `paprsek view`: a window on the GPU renderer that renders again whenever something
//! changes — the window's size, the scene file (watched), a setting key, the camera under
//! the mouse — and otherwise sleeps. Frames stay on the device and reach the window through
//! `present` (no host copy); the title shows the GPU's own frame time.
//!
//! winit drives the window; it loads X11 or Wayland only when a window opens, so nothing
//! else in paprsek needs a window system at run time.

mod orbit;
mod present;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use winit::application::ApplicationHandler;
use winit::dpi::{PhysicalPosition, PhysicalSize};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{Key, NamedKey};
use winit::raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use winit::window::{Window, WindowId};

use crate::bvh::Accel;
use crate::gpu::{DeviceFrame, FrameProfile, GpuRenderer, Precision, SCHEDULES};
use crate::scene::{self, Camera, RenderSettings, Scene, MAX_DEPTH, MAX_SAMPLES};
use crate::vk::{ContextOptions, Surface};
use crate::{Error, Result};

pub use orbit::Orbit;
pub use present::{Outcome, Presenter};

/// What `paprsek view` was asked for.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    pub scene: PathBuf,
    pub context: ContextOptions,
    /// A schedule's name or `auto`.
    pub schedule: String,
    pub precision: Precision,
    pub accel: Accel,
    pub samples: u32,
    /// Replaces the Screen block's depth.
    pub depth: Option<u32>,
    /// The window's first inner width and height in pixels (default the Screen block's;
    /// one of them alone keeps the block's aspect).
    pub width: Option<u32>,
    pub height: Option<u32>,
    /// Render continuously and end after this many presented frames.
    pub frames: Option<u64>,
    /// When the view ends, write the last presented frame, read back from the swapchain.
    pub screenshot: Option<PathBuf>,
    /// A line on stderr for every presented frame.
    pub verbose: bool,
}

/// How long the scene file must be quiet before it is read again: editors save in bursts
/// (truncate, write, rename), and a read in between would see half a file.
const SETTLE: Duration = Duration::from_millis(40);

/// Failed presents in a row after which the view ends with the error: a new swapchain
/// fixes a passing failure, not a lasting one.
const MAX_FAILED_PRESENTS: u32 = 3;
/// Radians the camera turns per pixel the mouse moves.
const TURN_PER_PIXEL: f64 = 0.008;
/// The distance changes by this factor per pixel of right-button drag, and per 1/8 of it
/// per wheel step.
const DOLLY_PER_PIXEL: f64 = 1.01;

/// The keys, for `H` and the documentation.
pub const KEYS: &str = "\
  mouse: left-drag orbits, right-drag or wheel moves nearer and farther
  Up / Down      depth + 1 / - 1
  + / -          samples per pixel x 2 / / 2
  S              next schedule (auto, megakernel, wavefront, thesis)
  P              precision f32 / f64
  B              BVH on / off
  W              write the frame (PNG as shown, EXR linear) into the current folder
  C              write the camera back into the scene file
  R              the scene file's camera again
  H              these keys
  Q / Escape     quit";

/// Events from the watcher and signal threads.
#[derive(Debug)]
enum Wake {
    SceneChanged,
    Quit,
}

/// Opens the view and runs it until the window closes (or `frames` are presented); then
/// writes the screenshot if one was asked for.
pub fn run(options: ViewOptions) -> Result<()> {
    let bytes = read_scene(&options.scene)?;
    let parsed = scene::parse_file_bytes(&options.scene, &bytes)?;
    for warning in &parsed.warnings {
        eprintln!("warning: {warning}");
    }
    if let Some(path) = &options.screenshot {
        crate::image::check_output_path(path)?;
    }
    // It parsed, so it is UTF-8.
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let event_loop = open_event_loop()?;
    let proxy = event_loop.create_proxy();
    let _watcher = watch(&options.scene, proxy.clone())?;
    listen_for_signals(proxy)?;
    let mut app = App::new(options, parsed.scene, text);
    event_loop
        .run_app(&mut app)
        .map_err(|e| Error::Gpu(format!("the window's event loop failed: {e}")))?;
    app.finish()
}

fn read_scene(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|source| Error::Read {
        path: path.to_owned(),
        source,
    })
}

/// The event loop, or a clear error where there is no display to open a window on.
fn open_event_loop() -> Result<EventLoop<Wake>> {
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        let set = |name: &str| std::env::var_os(name).is_some_and(|v| !v.is_empty());
        if !set("DISPLAY") && !set("WAYLAND_DISPLAY") && !set("WAYLAND_SOCKET") {
            return Err(Error::NoDisplay(
                "there is no display to open a window on: neither DISPLAY nor \
                 WAYLAND_DISPLAY is set. Run `paprsek view` in a desktop session, or under \
                 a virtual X server (`xvfb-run paprsek view ...`); `paprsek render` needs no \
                 display"
                    .into(),
            ));
        }
    }
    // winit panics, rather than failing, on some displays it cannot reach.
    let built = std::panic::catch_unwind(|| EventLoop::<Wake>::with_user_event().build());
    match built {
        Ok(Ok(event_loop)) => Ok(event_loop),
        Ok(Err(e)) => Err(Error::NoDisplay(format!(
            "cannot open a window: {e}. Check DISPLAY or WAYLAND_DISPLAY; `paprsek render` \
             needs no display"
        ))),
        Err(_) => Err(Error::NoDisplay(
            "cannot open a window: the window system could not be reached (see the message \
             above). Check DISPLAY or WAYLAND_DISPLAY; `paprsek render` needs no display"
                .into(),
        )),
    }
}

/// Watches the scene's folder (editors often replace a file rather than write it) for
/// changes to the scene file.
fn watch(scene: &Path, proxy: EventLoopProxy<Wake>) -> Result<notify::RecommendedWatcher> {
    use notify::Watcher;
    let name = scene.file_name().map(|n| n.to_owned());
    let folder = match scene.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    let mut watcher = notify::recommended_watcher(move |event: notify::Result<notify::Event>| {
        let Ok(event) = event else { return };
        if event.kind.is_access() {
            return;
        }
        if event
            .paths
            .iter()
            .any(|p| p.file_name().map(|n| n.to_owned()) == name)
        {
            let _ = proxy.send_event(Wake::SceneChanged);
        }
    })
    .map_err(|e| Error::Gpu(format!("cannot watch {}: {e}", scene.display())))?;
    watcher
        .watch(&folder, notify::RecursiveMode::NonRecursive)
        .map_err(|e| Error::Gpu(format!("cannot watch {}: {e}", folder.display())))?;
    Ok(watcher)
}

/// Ctrl-C and SIGTERM end the view as closing the window does.
fn listen_for_signals(proxy: EventLoopProxy<Wake>) -> Result<()> {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])
            .map_err(|e| Error::Gpu(format!("cannot listen for signals: {e}")))?;
        std::thread::spawn(move || {
            for _ in signals.forever() {
                let _ = proxy.send_event(Wake::Quit);
            }
        });
    }
    #[cfg(not(unix))]
    let _ = proxy;
    Ok(())
}

/// The settings the keys change.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Settings {
    depth: u32,
    schedule: usize,
    precision: Precision,
    samples: u32,
    accel: Accel,
}

/// The window, the renderer on its device, and what the view shows.
struct App {
    // Declared in drop order: the swapchain and surface go before the device, the device
    // before the window.
    presenter: Option<Presenter>,
    prepared: Option<crate::gpu::PreparedScene>,
    frame: Option<DeviceFrame>,
    renderer: Option<GpuRenderer>,
    window: Option<Arc<Window>>,
    options: ViewOptions,
    /// The last scene that parsed, and the text it came from.
    scene: Scene,
    text: String,
    orbit: Orbit,
    settings: Settings,
    /// The settings of the frame on screen: where a refused change goes back to.
    shown_settings: Settings,
    /// Why the shown frame is not of the file as it is now.
    scene_error: Option<String>,
    /// A passing remark for the title (a file written, a setting refused).
    note: Option<String>,
    profile: Option<FrameProfile>,
    /// The frame must be rendered again (it no longer shows what is asked for).
    dirty: bool,
    /// The scene must be uploaded again (camera, precision or acceleration changed).
    stale_upload: bool,
    occluded: bool,
    presented: u64,
    /// Frames rendered: a window system may ask for a present again with nothing changed,
    /// which shows the last frame again without rendering it.
    rendered: u64,
    /// Presents that failed since the last one that did not.
    failed_presents: u32,
    reload_at: Option<Instant>,
    drag: Option<MouseButton>,
    cursor: Option<PhysicalPosition<f64>>,
    error: Option<Error>,
}

impl App {
    fn new(options: ViewOptions, scene: Scene, text: String) -> App {
        let schedule = SCHEDULES
            .iter()
            .position(|s| *s == options.schedule)
            .unwrap_or(0);
        let settings = Settings {
            depth: options.depth.unwrap_or(scene.screen().depth),
            schedule,
            precision: options.precision,
            samples: options.samples,
            accel: options.accel,
        };
        App {
            presenter: None,
            prepared: None,
            frame: None,
            renderer: None,
            window: None,
            orbit: Orbit::of_scene(scene.camera, &scene),
            scene,
            text,
            settings,
            shown_settings: settings,
            options,
            scene_error: None,
            note: None,
            profile: None,
            dirty: true,
            stale_upload: true,
            occluded: false,
            presented: 0,
            rendered: 0,
            failed_presents: 0,
            reload_at: None,
            drag: None,
            cursor: None,
            error: None,
        }
    }

    fn name(&self) -> String {
        self.options
            .scene
            .file_name()
            .map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned())
    }

    /// Opens the window, the device with a surface on it, and the swapchain.
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (w, h) = self
            .scene
            .screen()
            .size_for(self.options.width, self.options.height);
        let attributes = Window::default_attributes()
            .with_title(format!("paprsek view — {}", self.name()))
            .with_inner_size(PhysicalSize::new(w, h));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| Error::NoDisplay(format!("cannot open a window: {e}")))?,
        );
        let display = window
            .display_handle()
            .map_err(|e| Error::NoDisplay(format!("the window has no display handle: {e}")))?
            .as_raw();
        let handle = window
            .window_handle()
            .map_err(|e| Error::NoDisplay(format!("the window has no handle: {e}")))?
            .as_raw();
        let mut context = self.options.context.clone();
        context.surface_extensions = Surface::required_extensions(display)?;
        // The swapchain's hazards are the view's own: check them with the rest.
        context.sync_validation = context.validation;
        let s = self.settings;
        let renderer = GpuRenderer::new(&context)?
            .with_schedule(SCHEDULES[s.schedule])?
            .with_precision(s.precision)
            .with_accel(s.accel)
            .with_samples(s.samples);
        let size = window.inner_size();
        // SAFETY: the handles come from the live window, which the app keeps until after
        // the presenter is dropped (field order).
        let presenter = unsafe {
            Presenter::new(
                renderer.context(),
                display,
                handle,
                (size.width, size.height),
                self.options.screenshot.is_some(),
            )?
        };
        eprintln!(
            "paprsek view: {} on {} ({}); press H for the keys",
            self.name(),
            renderer.device().name,
            presenter.describe()
        );
        self.renderer = Some(renderer);
        self.presenter = Some(presenter);
        window.request_redraw();
        self.window = Some(window);
        Ok(())
    }

    /// Renders if anything changed, and presents. Settings the renderer refuses (bad input,
    /// such as the thesis schedule past its depth) are undone with a note, and the frame
    /// of the settings before them is rendered again; any other failure ends the view.
    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        match self.render_and_present(event_loop) {
            Err(e) if e.is_bad_input() && self.settings != self.shown_settings => {
                self.say(format!("refused: {e}"));
                self.settings = self.shown_settings;
                self.apply_settings()?;
                // The frame on screen is of these settings; the upload may have gone.
                self.dirty = false;
                self.stale_upload = true;
                self.update_title();
                Ok(())
            }
            other => other,
        }
    }

    /// Gives the renderer the settings in force.
    fn apply_settings(&mut self) -> Result<()> {
        let s = self.settings;
        if let Some(r) = &mut self.renderer {
            r.set_schedule(SCHEDULES[s.schedule])?;
            let o = r.options_mut();
            o.precision = s.precision;
            o.samples = s.samples;
            o.accel = s.accel;
        }
        Ok(())
    }

    fn render_and_present(&mut self, event_loop: &ActiveEventLoop) -> Result<()> {
        let (Some(renderer), Some(presenter), Some(window)) =
            (&mut self.renderer, &mut self.presenter, &self.window)
        else {
            return Ok(());
        };
        if self.occluded {
            return Ok(());
        }
        let Some((width, height)) = presenter.frame_size(renderer.context())? else {
            // No area (minimised): a resize brings the next frame.
            return Ok(());
        };
        let settings = RenderSettings {
            width,
            height,
            depth: self.settings.depth,
        };
        let resized = self
            .frame
            .as_ref()
            .is_none_or(|f| (f.width, f.height) != (width, height));
        if self.dirty || resized {
            if self.stale_upload || self.prepared.is_none() {
                let mut scene = self.scene.clone();
                scene.camera = self.orbit.camera;
                // The old upload's memory goes before the new one is made.
                self.prepared = None;
                self.prepared = Some(renderer.prepare(&scene)?);
                self.stale_upload = false;
            }
            let prepared = self.prepared.as_ref().expect("prepared above");
            // Let go of the last frame, which may sit in buffers of another plan that the
            // engine frees for this one.
            self.frame = None;
            let (frame, profile) = renderer.render_on_device(prepared, &settings)?;
            self.frame = Some(frame);
            self.profile = Some(profile);
            self.rendered += 1;
            self.dirty = false;
            self.shown_settings = self.settings;
        }
        let frame = self.frame.as_ref().expect("rendered above");
        match presenter.present(renderer.context(), frame)? {
            Outcome::Presented => {
                self.presented += 1;
                self.failed_presents = 0;
                self.update_title();
                if self.options.verbose {
                    eprintln!(
                        "paprsek view: frame {} presented: {} · render {}",
                        self.presented,
                        self.status(),
                        self.rendered
                    );
                }
                if let Some(n) = self.options.frames {
                    if self.presented >= n {
                        event_loop.exit();
                        return Ok(());
                    }
                    // Frames on demand: every one rendered again.
                    self.dirty = true;
                    window.request_redraw();
                }
            }
            // The swapchain is made again for the next try.
            Outcome::Skipped => window.request_redraw(),
            // So is it after a failed present; a window whose presents keep failing ends
            // the view rather than spinning.
            Outcome::Failed(why) => {
                self.failed_presents += 1;
                if self.failed_presents > MAX_FAILED_PRESENTS {
                    return Err(Error::Gpu(format!(
                        "{why}, {MAX_FAILED_PRESENTS} times in a row"
                    )));
                }
                window.request_redraw();
                self.say(format!("{why}; showing the frame again"));
                return Ok(());
            }
        }

        self.update_title();
        Ok(())
    }

    /// The settings in force and the GPU's time for the last frame.
    fn status(&self) -> String {
        let s = &self.settings;
        let (size, schedule, ms) = match (&self.frame, &self.profile) {
            (Some(f), Some(p)) => (
                format!("{}x{}", f.width, f.height),
                p.schedule,
                p.frame_ms.map_or_else(
                    || "no GPU timestamps".into(),
                    |ms| format!("{ms:.1} ms GPU"),
                ),
            ),
            _ => ("-".into(), SCHEDULES[s.schedule], "not rendered".into()),
        };
        let chosen = SCHEDULES[s.schedule];
        let schedule = if chosen == "auto" {
            format!("auto: {schedule}")
        } else {
            schedule.to_owned()
        };
        format!(
            "{size} · depth {} · {schedule} · {} · {} spp · {} — {ms}",
            s.depth,
            s.precision,
            s.samples,
            s.accel.name()
        )
    }

    fn update_title(&self) {
        let Some(window) = &self.window else { return };
        let mut title = format!("paprsek view — {} — {}", self.name(), self.status());
        if let Some(e) = &self.scene_error {
            let first = e.lines().next().unwrap_or_default();
            title = format!(
                "paprsek view — {} — ERROR: {first} (showing the last good frame)",
                self.name()
            );
        } else if let Some(n) = &self.note {
            title.push_str(&format!(" — {n}"));
        }
        window.set_title(&title);
    }

    fn changed(&mut self, upload: bool) {
        self.dirty = true;
        self.stale_upload |= upload;
        if let Some(w) = &self.window {
            w.request_redraw();
        }
    }

    /// Reads the scene file again; a file that no longer parses leaves the last good scene
    /// on screen and says why.
    fn reload(&mut self) {
        let bytes = match read_scene(&self.options.scene) {
            Ok(b) => b,
            Err(e) => {
                self.report_scene_error(e.to_string());
                return;
            }
        };
        if bytes == self.text.as_bytes() && self.scene_error.is_none() {
            return;
        }
        match scene::parse_file_bytes(&self.options.scene, &bytes) {
            Ok(parsed) => {
                for warning in &parsed.warnings {
                    eprintln!("warning: {warning}");
                }
                let camera_changed = parsed.scene.camera != self.scene.camera;
                let screen_changed = parsed.scene.screen() != self.scene.screen();
                self.scene = parsed.scene;
                self.text = String::from_utf8_lossy(&bytes).into_owned();
                if camera_changed {
                    self.orbit = Orbit::of_scene(self.scene.camera, &self.scene);
                }
                if screen_changed && self.options.depth.is_none() {
                    self.settings.depth = self.scene.screen().depth;
                }
                let was_broken = self.scene_error.take().is_some();
                eprintln!(
                    "paprsek view: reloaded {}{}",
                    self.options.scene.display(),
                    if was_broken { " (fixed)" } else { "" }
                );
                self.note = None;
                self.changed(true);
            }
            Err(e) => self.report_scene_error(e.to_string()),
        }
    }

    fn report_scene_error(&mut self, message: String) {
        eprintln!("paprsek view: {message}\npaprsek view: the last good frame stays until the file is fixed");
        self.scene_error = Some(message);
        self.update_title();
    }

    /// Says `note` on stderr and in the title.
    fn say(&mut self, note: String) {
        eprintln!("paprsek view: {note}");
        self.note = Some(note);
        self.update_title();
    }

    fn key(&mut self, key: &Key) -> Result<()> {
        let s = &mut self.settings;
        match key.as_ref() {
            Key::Named(NamedKey::ArrowUp) if s.depth < MAX_DEPTH => {
                s.depth += 1;
                self.changed(false);
            }
            Key::Named(NamedKey::ArrowDown) if s.depth > 0 => {
                s.depth -= 1;
                self.changed(false);
            }
            Key::Character("+" | "=") if s.samples < MAX_SAMPLES => {
                s.samples = (s.samples * 2).min(MAX_SAMPLES);
                let samples = s.samples;
                self.with_renderer(|r| r.options_mut().samples = samples);
                self.changed(false);
            }
            Key::Character("-" | "_") if s.samples > 1 => {
                s.samples /= 2;
                let samples = s.samples;
                self.with_renderer(|r| r.options_mut().samples = samples);
                self.changed(false);
            }
            Key::Character("s" | "S") => {
                s.schedule = (s.schedule + 1) % SCHEDULES.len();
                let name = SCHEDULES[s.schedule];
                if let Some(r) = &mut self.renderer {
                    r.set_schedule(name)?;
                }
                self.changed(false);
            }
            Key::Character("p" | "P") => {
                let next = match s.precision {
                    Precision::F32 => Precision::F64,
                    Precision::F64 => Precision::F32,
                };
                let has_f64 = self
                    .renderer
                    .as_ref()
                    .is_some_and(|r| r.context().enabled.float64);
                if next == Precision::F64 && !has_f64 {
                    self.say("this device has no shaderFloat64: f64 is not available".into());
                } else {
                    s.precision = next;
                    self.with_renderer(|r| r.options_mut().precision = next);
                    self.changed(true);
                }
            }
            Key::Character("b" | "B") => {
                s.accel = match s.accel {
                    Accel::Bvh => Accel::None,
                    Accel::None => Accel::Bvh,
                };
                let accel = s.accel;
                self.with_renderer(|r| r.options_mut().accel = accel);
                self.changed(true);
            }
            Key::Character("w" | "W") => self.write_frame()?,
            Key::Character("c" | "C") => self.write_camera(),
            Key::Character("r" | "R") => {
                self.orbit = Orbit::of_scene(self.scene.camera, &self.scene);
                self.changed(true);
            }
            Key::Character("h" | "H") => eprintln!("paprsek view keys:\n{KEYS}"),
            _ => {}
        }
        Ok(())
    }

    fn with_renderer(&mut self, f: impl FnOnce(&mut GpuRenderer)) {
        if let Some(r) = &mut self.renderer {
            f(r);
        }
    }

    /// Writes the frame on screen as a PNG (the bytes shown) and an EXR (linear values),
    /// under the first free name `SCENE-N` in the current folder.
    fn write_frame(&mut self) -> Result<()> {
        let (Some(renderer), Some(frame)) = (&mut self.renderer, &self.frame) else {
            return Ok(());
        };
        let image = renderer.download(frame)?;
        let stem = self
            .options
            .scene
            .file_stem()
            .map_or_else(|| "frame".into(), |s| s.to_string_lossy().into_owned());
        let free = (1..10_000).map(|n| format!("{stem}-{n}")).find(|base| {
            !Path::new(&format!("{base}.png")).exists()
                && !Path::new(&format!("{base}.exr")).exists()
        });
        let Some(base) = free else {
            self.say(format!("no free name {stem}-N.png is left in this folder"));
            return Ok(());
        };
        let written = image
            .save(Path::new(&format!("{base}.png")))
            .and_then(|()| image.save(Path::new(&format!("{base}.exr"))));
        match written {
            Ok(()) => self.say(format!("wrote {base}.png and {base}.exr")),
            Err(e) => self.say(format!("{e}")),
        }
        Ok(())
    }

    /// Writes the camera on screen into the scene file's camera block, leaving the rest of
    /// the file as it is; the file is replaced whole or not at all.
    fn write_camera(&mut self) {
        let path = self.options.scene.clone();
        let camera: Camera = self.orbit.camera;
        let Some(text) = scene::replace_camera(
            &self.text,
            &camera,
            self.orbit.target,
            self.scene.screen().width,
        ) else {
            self.say(format!(
                "{} has no <Camera> block to write into",
                path.display()
            ));
            return;
        };
        // The new text must read back as this camera, before anything is written.
        if let Err(e) = scene::parse_str(&text, &path.display().to_string()) {
            self.say(format!(
                "the camera was not written: the file would not parse ({e})"
            ));
            return;
        }
        let written = crate::image::write_atomically(&path, |out| {
            out.write_all(text.as_bytes()).map_err(|e| e.to_string())
        });
        match written {
            Ok(()) => self.say(format!("wrote the camera into {}", path.display())),
            Err(e) => self.say(format!("{e}")),
        }
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        if self.error.is_none() {
            self.error = Some(e);
        }
        event_loop.exit();
    }

    /// After the loop: the error that ended it, or the screenshot.
    fn finish(mut self) -> Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if let Some(path) = &self.options.screenshot {
            let image = self
                .presenter
                .as_ref()
                .map(|p| p.last_presented())
                .transpose()?
                .flatten()
                .ok_or_else(|| {
                    Error::Gpu("no frame was presented, so no screenshot was written".into())
                })?;
            image.save(path)?;
            eprintln!(
                "paprsek view: wrote {} ({}x{}, the last frame presented, read back from the swapchain)",
                path.display(),
                image.width,
                image.height
            );
        }
        Ok(())
    }
}

impl ApplicationHandler<Wake> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        event_loop.set_control_flow(ControlFlow::Wait);
        if self.window.is_none() {
            if let Err(e) = self.open(event_loop) {
                self.fail(event_loop, e);
            }
        }
    }

    fn user_event(&mut self, event_loop: &ActiveEventLoop, event: Wake) {
        match event {
            Wake::SceneChanged => self.reload_at = Some(Instant::now() + SETTLE),
            Wake::Quit => event_loop.exit(),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let result = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(size) => {
                if let Some(p) = &mut self.presenter {
                    p.resize((size.width, size.height));
                }
                if let Some(w) = &self.window {
                    w.request_redraw();
                }
                Ok(())
            }
            WindowEvent::Occluded(occluded) => {
                self.occluded = occluded;
                if !occluded {
                    if let Some(w) = &self.window {
                        w.request_redraw();
                    }
                }
                Ok(())
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key.as_ref() {
                    Key::Named(NamedKey::Escape) | Key::Character("q" | "Q") => {
                        event_loop.exit();
                        Ok(())
                    }
                    _ => self.key(&event.logical_key),
                }
            }
            WindowEvent::MouseInput { state, button, .. } => {
                self.drag = (state == ElementState::Pressed).then_some(button);
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                if let (Some(button), Some(last)) = (self.drag, self.cursor) {
                    let (dx, dy) = (position.x - last.x, position.y - last.y);
                    match button {
                        MouseButton::Left => {
                            self.orbit
                                .rotate(-dx * TURN_PER_PIXEL, -dy * TURN_PER_PIXEL);
                            self.changed(true);
                        }
                        MouseButton::Right => {
                            self.orbit.dolly(DOLLY_PER_PIXEL.powf(dy));
                            self.changed(true);
                        }
                        _ => {}
                    }
                }
                self.cursor = Some(position);
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 20.0,
                };
                self.orbit.dolly(DOLLY_PER_PIXEL.powf(-8.0 * steps));
                self.changed(true);
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        match self.reload_at {
            Some(at) if Instant::now() >= at => {
                self.reload_at = None;
                self.reload();
                event_loop.set_control_flow(ControlFlow::Wait);
            }
            Some(at) => event_loop.set_control_flow(ControlFlow::WaitUntil(at)),
            None => event_loop.set_control_flow(ControlFlow::Wait),
        }
    }
}
