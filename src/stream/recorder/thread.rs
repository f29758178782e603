//! The recorder thread: it owns the `RecordingStream`, turns each message from the simulation
//! thread into Rerun archetypes (points per class, arrows, the grid slice and interface, metric
//! columns, log lines, the blow-up marker) and logs them.
//!
//! Why one file of some 750 lines: one method per entity of the recording's layout, all logging
//! through the same stream and counters; split by entity, each file would re-import the lot.

use super::*;

/// The recorder thread's state.
pub(super) struct Recorder {
    rec: RecordingStream,
    info: RunInfo,
    opts: RecorderOptions,
    counters: Arc<Counters>,
    metric_paths: Vec<rerun::EntityPath>,
    set_paths: Vec<rerun::EntityPath>,
    pending_rows: Vec<MetricsRow>,
    speed_max: f32,
    /// Top of the grid slice's speed colours so far, m/s.
    grid_speed_max: f32,
    /// The last frame recorded, kept to draw a blow-up's particle where it was last seen.
    last_frame: Option<FrameMsg>,
    /// The blow-up the run stopped on, marked once every frame is in.
    blow_up: Option<BlowUp>,
    layers_shown: bool,
    /// Whether dropped band columns are on show (to clear them once the band is flat again).
    band_shown: bool,
    forces_shown: bool,
    reported_drops: u64,
    last_drop_warning: Option<Instant>,
    last_step: u64,
    last_time: f64,
}

/// Metric rows are sent in columns of up to this many rows. Every column is a chunk of its own
/// with about 1 kB of schema, so short columns would make the metrics dominate the file.
const ROWS_PER_BATCH: usize = 1024;
/// How often the recorder wakes up when idle.
const IDLE_TICK: Duration = Duration::from_millis(500);
/// At most one drop warning into the recording per this interval.
const DROP_WARNING_INTERVAL: Duration = Duration::from_secs(2);

type RecResult<T = ()> = Result<T, rerun::RecordingStreamError>;

impl Recorder {
    pub(super) fn new(
        rec: RecordingStream,
        info: RunInfo,
        opts: RecorderOptions,
        counters: Arc<Counters>,
    ) -> Self {
        let metric_paths = info
            .metric_names
            .iter()
            .map(|n| layout::metric_path(n))
            .collect();
        let set_paths = info.sets.iter().map(|n| layout::set_path(n)).collect();
        Self {
            rec,
            info,
            opts,
            counters,
            metric_paths,
            set_paths,
            pending_rows: Vec::new(),
            speed_max: 0.0,
            grid_speed_max: 0.0,
            last_frame: None,
            blow_up: None,
            layers_shown: false,
            band_shown: false,
            forces_shown: false,
            reported_drops: 0,
            last_drop_warning: None,
            last_step: 0,
            last_time: 0.0,
        }
    }

    pub(super) fn run(
        mut self,
        frames: Receiver<FrameMsg>,
        events: Receiver<Event>,
        recycle: Sender<FrameMsg>,
        gate: Arc<Gate>,
    ) -> anyhow::Result<()> {
        let result = self.run_loop(frames, events, recycle, gate);
        let closing = self.close();
        result?;
        closing
    }

    fn run_loop(
        &mut self,
        frames: Receiver<FrameMsg>,
        events: Receiver<Event>,
        recycle: Sender<FrameMsg>,
        gate: Arc<Gate>,
    ) -> anyhow::Result<()> {
        self.log_static_scene()
            .context("logging the static scene")?;
        let closed_frames = never::<FrameMsg>();
        let closed_events = never::<Event>();
        let mut frames_open = true;
        let mut events_open = true;
        let mut last_flush = Instant::now();
        loop {
            gate.wait();
            // Events first: they are small, and log lines read best next to their frame.
            loop {
                match events.try_recv() {
                    Ok(ev) => self.event(ev)?,
                    Err(TryRecvError::Empty) => break,
                    Err(TryRecvError::Disconnected) => {
                        events_open = false;
                        break;
                    }
                }
            }
            if !frames_open && !events_open {
                break;
            }
            if self
                .opts
                .live_flush
                .is_some_and(|every| last_flush.elapsed() >= every)
            {
                self.flush_rows()?;
                last_flush = Instant::now();
            }
            let fr = if frames_open { &frames } else { &closed_frames };
            let er = if events_open { &events } else { &closed_events };
            select! {
                recv(fr) -> msg => match msg {
                    Ok(f) => {
                        self.frame(&f)?;
                        if let Some(old) = self.last_frame.replace(f) {
                            let _ = recycle.try_send(old);
                        }
                    }
                    Err(_) => frames_open = false,
                },
                recv(er) -> msg => match msg {
                    Ok(ev) => self.event(ev)?,
                    Err(_) => events_open = false,
                },
                default(self.opts.live_flush.unwrap_or(IDLE_TICK).min(IDLE_TICK)) => {}
            }
        }
        Ok(())
    }

    /// Sends what is pending, notes any drops, and finalises the stream (the `.rrd` footer is
    /// written when the last handle to the stream goes).
    fn close(mut self) -> anyhow::Result<()> {
        if let Err(e) = self.mark_blow_up() {
            eprintln!("stream: marking the blow-up's particle: {e}");
        }
        let rows = self.flush_rows();
        self.report_drops(true);
        if !self.opts.linger.is_zero() {
            std::thread::sleep(self.opts.linger);
        }
        if let Err(e) = self.rec.flush_with_timeout(self.opts.finish_timeout) {
            eprintln!("stream: flushing the recording: {e}");
        }
        drop(self.rec);
        rows.map_err(Into::into)
    }

    fn set_time(&mut self, step: u64, time: f64) {
        self.rec.set_time_sequence(TIMELINE_STEP, step as i64);
        self.rec.set_duration_secs(TIMELINE_SIM_TIME, time);
        self.last_step = self.last_step.max(step);
        if time > self.last_time {
            self.last_time = time;
        }
    }

    fn log_static_scene(&mut self) -> RecResult {
        let info = &self.info;
        let rec = &self.rec;
        if !info.scene_name.is_empty() {
            rec.send_recording_name(info.scene_name.clone())?;
        }
        rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP())?;
        rec.log_static(layout::FLUID, &layout::annotation_context())?;
        let r = info.particle_radius;
        for c in ParticleClass::ALL {
            let mut p = rerun::Points3D::update_fields().with_class_ids([layout::class_id(c)]);
            if r > 0.0 {
                p = p.with_radii([r]);
            }
            rec.log_static(layout::class_path(c), &p)?;
        }
        if self.opts.arrows && r > 0.0 {
            rec.log_static(
                layout::VELOCITY,
                &rerun::Arrows3D::update_fields().with_radii([0.25 * r]),
            )?;
        }
        let size = info.container.size();
        if size.cmpgt(glam::Vec3::ZERO).all() {
            rec.log_static(
                layout::CONTAINER,
                &layout::boxes(&[info.container])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(200, 200, 200, 255)])
                    .with_fill_mode(rerun::FillMode::MajorWireframe)
                    .with_labels(["container"])
                    .with_show_labels(false),
            )?;
        }
        for solid in &info.solids {
            rec.log_static(
                format!("{}/{}", layout::SOLIDS, solid.name),
                &layout::solid_mesh(&solid.mesh),
            )?;
        }
        let gauges = &info.instruments.gauges;
        if !gauges.is_empty() {
            rec.log_static(
                layout::GAUGE_WIRES,
                &rerun::LineStrips3D::new(gauges.iter().map(|g| [g.foot, g.head]))
                    .with_radii([rerun::Radius::new_ui_points(1.0)])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(160, 160, 160, 200)])
                    .with_labels(gauges.iter().map(|g| g.name.clone()))
                    .with_show_labels(false),
            )?;
        }
        rec.log_static(
            layout::SCENE_FILE,
            &rerun::TextDocument::new(info.scene_text.clone())
                .with_media_type(rerun::MediaType::plain_text()),
        )?;
        rec.log_static(
            layout::STAGES,
            &rerun::TextDocument::new(info.stages.join("\n"))
                .with_media_type(rerun::MediaType::plain_text()),
        )?;
        rec.log_static(
            layout::EFFECTS,
            &rerun::TextDocument::new(info.effects.join("\n"))
                .with_media_type(rerun::MediaType::plain_text()),
        )?;
        rec.log_static(
            layout::SUMMARY,
            &rerun::TextDocument::from_markdown(layout::summary_markdown(info)),
        )?;
        if self.opts.show_sets {
            for (k, path) in self.set_paths.iter().enumerate() {
                let c = layout::set_color(k);
                let mut p = rerun::Points3D::update_fields()
                    .with_colors([rerun::Color::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])]);
                if r > 0.0 {
                    p = p.with_radii([1.15 * r]);
                }
                rec.log_static(path.clone(), &p)?;
            }
        }
        layout::blueprint(info, self.opts.show_sets && !info.sets.is_empty()).send(
            rec,
            rerun::blueprint::BlueprintActivation {
                make_active: true,
                make_default: true,
            },
        )?;
        Ok(())
    }

    /// Draws the particle the blow-up report names at `fluid/blow_up`, at the blow-up's time,
    /// where the last recorded frame has it.
    fn mark_blow_up(&mut self) -> RecResult {
        let Some(b) = self.blow_up.take() else {
            return Ok(());
        };
        let seen = self.last_frame.as_ref().and_then(|f| {
            let i = f.ids.iter().position(|&id| id == b.particle)?;
            Some((f.step, *f.positions.get(i)?))
        });
        self.set_time(b.step, b.time);
        let Some((seen_at, x)) = seen else {
            self.rec.log(
                layout::LOG,
                &rerun::TextLog::new(format!(
                    "the blow-up's particle {} is in no recorded frame: not marked",
                    b.particle
                ))
                .with_level(rerun::TextLogLevel::WARN),
            )?;
            return Ok(());
        };
        let r = if self.info.particle_radius > 0.0 {
            3.0 * self.info.particle_radius
        } else {
            0.01
        };
        let [cr, cg, cb, ca] = layout::ALERT_COLOR;
        let label = format!(
            "blow-up at step {}: particle {} (class {}): {} (drawn where step {seen_at} had it)",
            b.step,
            b.particle,
            b.class.name(),
            b.quantity
        );
        let marker = rerun::Points3D::new([x])
            .with_radii([r])
            .with_colors([rerun::Color::from_unmultiplied_rgba(cr, cg, cb, ca)])
            .with_labels([label])
            .with_show_labels(true);
        let id = rerun::AnyValues::default()
            .with_component_from_data("id", Arc::new(UInt32Array::from(vec![b.particle])));
        self.log_with_values(layout::BLOW_UP, &marker, &id)
    }

    /// Logs `archetype` at `path` with `values` beside it (the per-point numbers a hover shows).
    fn log_with_values(
        &self,
        path: &str,
        archetype: &impl rerun::AsComponents,
        values: &rerun::AnyValues,
    ) -> RecResult {
        let mut batches = archetype.as_serialized_batches();
        batches.extend(rerun::AsComponents::as_serialized_batches(values));
        self.rec.log(path, &batches)
    }

    fn event(&mut self, ev: Event) -> RecResult {
        match ev {
            Event::Metrics(row) => {
                self.pending_rows.push(row);
                if self.pending_rows.len() >= ROWS_PER_BATCH {
                    self.flush_rows()?;
                }
            }
            Event::Log {
                step,
                time,
                level,
                text,
            } => {
                self.set_time(step, time);
                let level = match level {
                    LogLevel::Info => rerun::TextLogLevel::INFO,
                    LogLevel::Warn => rerun::TextLogLevel::WARN,
                    LogLevel::Error => rerun::TextLogLevel::ERROR,
                };
                self.rec
                    .log(layout::LOG, &rerun::TextLog::new(text).with_level(level))?;
                self.counters.log_lines.fetch_add(1, Ordering::Relaxed);
            }
            Event::Stage(st) => self.stage(&st)?,
            Event::BlowUp(b) => {
                self.set_time(b.step, b.time);
                self.rec.log(
                    layout::LOG,
                    &rerun::TextLog::new(b.to_string()).with_level(rerun::TextLogLevel::ERROR),
                )?;
                self.counters.log_lines.fetch_add(1, Ordering::Relaxed);
                self.blow_up = Some(b);
            }
        }
        Ok(())
    }

    /// Sends the pending metric rows as one column per metric (non-finite values are left out).
    fn flush_rows(&mut self) -> RecResult {
        if self.pending_rows.is_empty() {
            return Ok(());
        }
        let rows = std::mem::take(&mut self.pending_rows);
        let mut steps = Vec::with_capacity(rows.len());
        let mut times = Vec::with_capacity(rows.len());
        let mut values = Vec::with_capacity(rows.len());
        for (k, path) in self.metric_paths.iter().enumerate() {
            steps.clear();
            times.clear();
            values.clear();
            for row in &rows {
                if let Some(&v) = row.values.get(k) {
                    if v.is_finite() {
                        steps.push(row.step as i64);
                        times.push(row.time);
                        values.push(v);
                    }
                }
            }
            if values.is_empty() {
                continue;
            }
            self.rec.send_columns(
                path.clone(),
                [
                    rerun::TimeColumn::new_sequence(TIMELINE_STEP, steps.iter().copied()),
                    rerun::TimeColumn::new_duration_secs(TIMELINE_SIM_TIME, times.iter().copied()),
                ],
                rerun::Scalars::new(values.iter().copied()).columns_of_unit_batches()?,
            )?;
        }
        if let Some(last) = rows.last() {
            self.last_step = self.last_step.max(last.step);
            if last.time > self.last_time {
                self.last_time = last.time;
            }
        }
        self.counters
            .rows_recorded
            .fetch_add(rows.len() as u64, Ordering::Relaxed);
        // Keep the allocation.
        let mut rows = rows;
        rows.clear();
        self.pending_rows = rows;
        Ok(())
    }

    /// Logs the drop count (scalar every frame under drop-oldest; a warning at most every few
    /// seconds, and always at the end when anything was dropped).
    fn report_drops(&mut self, at_end: bool) {
        let frames = self.counters.frames_dropped.load(Ordering::Relaxed);
        let events = self.counters.events_dropped.load(Ordering::Relaxed);
        let total = frames + events;
        if self.opts.policy == StreamPolicy::DropOldest && !at_end {
            let _ = self.rec.log(
                layout::DROPPED_FRAMES,
                &rerun::Scalars::single(frames as f64),
            );
        }
        let due = at_end
            || self
                .last_drop_warning
                .is_none_or(|t| t.elapsed() >= DROP_WARNING_INTERVAL);
        if total > self.reported_drops && due {
            if at_end {
                let (s, t) = (self.last_step, self.last_time);
                self.set_time(s, t);
            }
            let text = format!(
                "stream: {frames} frames and {events} metric rows/log lines dropped so far \
                 (the recorder fell behind; policy drop-oldest)"
            );
            let _ = self.rec.log(
                layout::LOG,
                &rerun::TextLog::new(text).with_level(rerun::TextLogLevel::WARN),
            );
            self.reported_drops = total;
            self.last_drop_warning = Some(Instant::now());
        }
    }

    fn frame(&mut self, f: &FrameMsg) -> RecResult {
        self.set_time(f.step, f.time);

        let n = f.positions.len();
        let class_of = |i: usize| f.classes.get(i).copied().unwrap_or_default() as usize;
        let mut counts = [0usize; 4];
        for i in 0..n {
            counts[class_of(i)] += 1;
        }
        let have_vel = f.velocities.len() == n && n > 0;
        let speeds: Vec<f32> = if have_vel {
            f.velocities
                .iter()
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
                .collect()
        } else {
            Vec::new()
        };
        let frame_max = speeds
            .iter()
            .copied()
            .filter(|s| s.is_finite())
            .fold(0.0f32, f32::max);
        self.speed_max = self.speed_max.max(frame_max);
        let vmax = self
            .opts
            .speed_max
            .unwrap_or(self.speed_max)
            .max(f32::MIN_POSITIVE);
        let colour_by_speed = self.opts.color_by == ColorBy::Speed && have_vel;
        let fields_ok = f.densities.len() == n && f.pressures.len() == n;
        let colour_by_field = self.opts.color_by.needs_fields() && fields_ok;
        let colour = colour_by_speed || colour_by_field;
        let rho0 = self.info.rest_density.max(f32::MIN_POSITIVE);
        let p_top = if self.info.pressure_scale > 0.0 {
            self.info.pressure_scale
        } else {
            1.0
        };
        let details = self.opts.point_details && f.ids.len() == n;
        let have_fields = details && f.densities.len() == n && f.pressures.len() == n;
        let have_sets = details && f.set_bits.len() == n && !self.info.sets.is_empty();

        let mut flat: [Vec<f32>; 4] = std::array::from_fn(|k| Vec::with_capacity(3 * counts[k]));
        let mut colours: [Vec<u32>; 4] =
            std::array::from_fn(|k| Vec::with_capacity(if colour { counts[k] } else { 0 }));
        let cap = |on: bool, k: usize| if on { counts[k] } else { 0 };
        let mut ids: [Vec<u32>; 4] = std::array::from_fn(|k| Vec::with_capacity(cap(details, k)));
        let mut speed: [Vec<f32>; 4] =
            std::array::from_fn(|k| Vec::with_capacity(cap(details && have_vel, k)));
        let mut density: [Vec<f32>; 4] =
            std::array::from_fn(|k| Vec::with_capacity(cap(have_fields, k)));
        let mut pressure: [Vec<f32>; 4] =
            std::array::from_fn(|k| Vec::with_capacity(cap(have_fields, k)));
        let mut sets: [Vec<u64>; 4] =
            std::array::from_fn(|k| Vec::with_capacity(cap(have_sets, k)));
        let mac = ParticleClass::Mac as usize;
        let mac_stride = self.opts.mac_stride.max(1);
        let mut mac_seen = 0usize;
        for (i, p) in f.positions.iter().enumerate() {
            let c = class_of(i);
            if c == mac && mac_stride > 1 {
                mac_seen += 1;
                if !(mac_seen - 1).is_multiple_of(mac_stride) {
                    continue;
                }
            }
            flat[c].extend_from_slice(p);
            if colour_by_speed {
                colours[c].push(layout::pack_color(layout::viridis(speeds[i] / vmax)));
            } else if colour_by_field && c != mac {
                let t = if self.opts.color_by == ColorBy::Density {
                    (f.densities[i] / rho0 - 1.0).abs() / DENSITY_ERROR_MAX
                } else {
                    f.pressures[i] / p_top
                };
                colours[c].push(layout::pack_color(layout::viridis(t)));
            }
            if details {
                ids[c].push(f.ids[i]);
                if have_vel {
                    speed[c].push(speeds[i]);
                }
                if have_fields && c != mac {
                    density[c].push(f.densities[i]);
                    pressure[c].push(f.pressures[i]);
                }
                if have_sets {
                    sets[c].push(f.set_bits[i]);
                }
            }
        }
        for (k, class) in ParticleClass::ALL.into_iter().enumerate() {
            let mut batches = vec![layout::vec3_batch(
                std::mem::take(&mut flat[k]),
                rerun::Points3D::descriptor_positions(),
            )];
            if colour_by_speed || (colour_by_field && k != mac) {
                batches.push(layout::color_batch(
                    std::mem::take(&mut colours[k]),
                    rerun::Points3D::descriptor_colors(),
                ));
            }
            if details {
                let mut any = rerun::AnyValues::default().with_component_from_data(
                    "id",
                    Arc::new(UInt32Array::from(std::mem::take(&mut ids[k]))),
                );
                if have_vel {
                    any = any.with_component_from_data(
                        "speed",
                        Arc::new(Float32Array::from(std::mem::take(&mut speed[k]))),
                    );
                }
                if have_fields && k != mac {
                    any = any
                        .with_component_from_data(
                            "density",
                            Arc::new(Float32Array::from(std::mem::take(&mut density[k]))),
                        )
                        .with_component_from_data(
                            "pressure",
                            Arc::new(Float32Array::from(std::mem::take(&mut pressure[k]))),
                        );
                }
                if have_sets {
                    let names = self.set_names(&sets[k]);
                    any = any.with_component_from_data("sets", Arc::new(names));
                }
                batches.extend(rerun::AsComponents::as_serialized_batches(&any));
            }
            self.rec.log(layout::class_path(class), &batches)?;
        }
        if colour_by_speed || (self.opts.arrows && have_vel) {
            self.rec
                .log(layout::SPEED_MAX, &rerun::Scalars::single(vmax as f64))?;
        }

        if self.opts.arrows && have_vel {
            self.log_arrows(f, &speeds, vmax)?;
        }
        self.log_layers(f.layers.as_ref())?;
        if let Some(g) = f.grid.as_ref().filter(|_| self.opts.mac_slice) {
            self.log_grid(g, "")?;
        }
        if self.opts.show_sets && !self.set_paths.is_empty() && f.set_bits.len() == n {
            self.log_sets(f)?;
        }
        self.log_forces(&f.forces)?;
        self.log_instruments(&f.readings)?;
        self.report_drops(false);
        self.counters
            .frames_recorded
            .fetch_add(1, Ordering::Relaxed);
        Ok(())
    }

    /// The particles after one stage, on the `stage` timeline, with the fields it wrote; the
    /// timeline is closed after, so ordinary frames do not carry it.
    fn stage(&mut self, st: &StageFrame) -> RecResult {
        let f = &st.frame;
        self.set_time(f.step, f.time);
        (self.rec).set_time_sequence(
            layout::TIMELINE_STAGE,
            layout::stage_sequence(f.step, st.index),
        );
        let flat: Vec<f32> = f.positions.iter().flatten().copied().collect();
        let colours: Vec<u32> = (f.classes.iter())
            .map(|&c| layout::pack_color(layout::class_color(c)))
            .collect();
        let mut batches = vec![
            layout::vec3_batch(flat, rerun::Points3D::descriptor_positions()),
            layout::color_batch(colours, rerun::Points3D::descriptor_colors()),
        ];
        let length = |v: &[f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let mut any = rerun::AnyValues::default()
            .with_component_from_data("id", Arc::new(UInt32Array::from(f.ids.clone())));
        for &field in st.changed {
            let values: Vec<f32> = match field {
                "density" => f.densities.clone(),
                "pressure" => f.pressures.clone(),
                "velocity" => f.velocities.iter().map(length).collect(),
                "acceleration" => st.accelerations.iter().map(length).collect(),
                _ => continue,
            };
            let name = match field {
                "velocity" => "speed",
                "acceleration" => "acceleration_magnitude",
                other => other,
            };
            any = any.with_component_from_data(name, Arc::new(Float32Array::from(values)));
        }
        if st.changed.contains(&"class") {
            let names: Vec<&str> = f.classes.iter().map(|c| c.name()).collect();
            any = any.with_component_from_data("class", Arc::new(StringArray::from(names)));
        }
        batches.extend(rerun::AsComponents::as_serialized_batches(&any));
        self.rec.log(layout::STAGE_PARTICLES, &batches)?;
        if let Some(g) = &f.grid {
            self.log_grid(g, layout::STAGE_PREFIX)?;
        }
        let writes = if st.changed.is_empty() {
            "no per-particle field".to_string()
        } else {
            st.changed.join(", ")
        };
        self.rec.log(
            layout::STAGE_LOG,
            &rerun::TextLog::new(format!(
                "step {}, stage {}: {} (writes {writes})",
                f.step + 1,
                st.index,
                st.name
            )),
        )?;
        self.rec.disable_timeline(layout::TIMELINE_STAGE);
        Ok(())
    }

    /// The names of the sets in each membership mask, comma-separated (`""` for none); masks
    /// repeat, so each distinct one is spelt once.
    fn set_names(&self, masks: &[u64]) -> StringArray {
        let mut spelt: std::collections::HashMap<u64, String> = std::collections::HashMap::new();
        for &mask in masks {
            spelt.entry(mask).or_insert_with(|| {
                (0..self.info.sets.len().min(64))
                    .filter(|&b| mask & (1u64 << b) != 0)
                    .map(|b| self.info.sets[b].as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            });
        }
        StringArray::from_iter_values(masks.iter().map(|m| spelt[m].as_str()))
    }

    fn log_arrows(&mut self, f: &FrameMsg, speeds: &[f32], vmax: f32) -> RecResult {
        let n = f.positions.len();
        let mut stride = self.opts.arrow_stride.max(1);
        if self.opts.arrow_limit > 0 {
            stride = stride.max(n.div_ceil(self.opts.arrow_limit));
        }
        let m = n.div_ceil(stride);
        let mut origins = Vec::with_capacity(3 * m);
        let mut vectors = Vec::with_capacity(3 * m);
        let mut colours = Vec::with_capacity(m);
        let s = self.opts.arrow_scale;
        for i in (0..n).step_by(stride) {
            let v = f.velocities[i];
            origins.extend_from_slice(&f.positions[i]);
            vectors.extend_from_slice(&[v[0] * s, v[1] * s, v[2] * s]);
            colours.push(layout::pack_color(layout::viridis(speeds[i] / vmax)));
        }
        let batches = vec![
            layout::vec3_batch(vectors, rerun::Arrows3D::descriptor_vectors()),
            layout::vec3_batch(origins, rerun::Arrows3D::descriptor_origins()),
            layout::color_batch(colours, rerun::Arrows3D::descriptor_colors()),
        ];
        self.rec.log(layout::VELOCITY, &batches)
    }

    fn log_grid(&mut self, g: &GridSlice, prefix: &str) -> RecResult {
        let frame_max = g
            .velocity
            .iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .filter(|s| s.is_finite())
            .fold(0.0f32, f32::max);
        self.grid_speed_max = self.grid_speed_max.max(frame_max);
        let style = grid::SliceStyle {
            pressure: grid::pressure_range(&self.info),
            speed_max: self.opts.speed_max.unwrap_or(self.grid_speed_max),
            arrow_scale: self.opts.arrows.then_some(self.opts.arrow_scale),
        };
        grid::log_slice(&self.rec, g, &style, prefix)
    }

    fn log_layers(&mut self, layers: Option<&Layers>) -> RecResult {
        let Some(l) = layers else {
            if self.layers_shown {
                self.rec.log(layout::INTERFACE, &rerun::Clear::flat())?;
                self.rec.log(layout::GRID_BOUNDS, &rerun::Clear::flat())?;
                self.layers_shown = false;
            }
            return self.log_band(&[]);
        };
        let g = l.grid_bounds;
        let c = g.center();
        let half = 0.5 * g.size();
        let thickness = (0.1 * self.info.particle_radius).max(1e-4);
        let heights = [l.sph_mixa, l.mixa_mixb, l.mixb_mac];
        let colours = layout::interface_colors();
        self.rec.log(
            layout::INTERFACE,
            &rerun::Boxes3D::from_centers_and_half_sizes(
                heights.map(|h| [c.x, h, c.z]),
                heights.map(|_| [half.x, thickness, half.z]),
            )
            .with_colors(
                colours.map(|k| rerun::Color::from_unmultiplied_rgba(k[0], k[1], k[2], k[3])),
            )
            .with_fill_mode(rerun::FillMode::Solid)
            .with_labels(["l (SPH/MIXA)", "l-2h (MIXA/MIXB)", "l-4h (MIXB/MAC)"])
            // Shown on hover; drawn, the three labels pile up in the middle of the view.
            .with_show_labels(false),
        )?;
        self.rec.log(
            layout::GRID_BOUNDS,
            &layout::boxes(&[g])
                .with_colors([rerun::Color::from_unmultiplied_rgba(120, 120, 120, 255)])
                .with_fill_mode(rerun::FillMode::MajorWireframe),
        )?;
        self.layers_shown = true;
        self.log_band(&l.dropped)
    }

    /// The dropped columns of a band that follows the surface, or a clear once none is.
    fn log_band(&mut self, dropped: &[([f32; 4], f32)]) -> RecResult {
        if dropped.is_empty() {
            if self.band_shown {
                self.rec.log(layout::BAND, &rerun::Clear::flat())?;
                self.band_shown = false;
            }
            return Ok(());
        }
        let thickness = (0.1 * self.info.particle_radius).max(1e-4);
        let colour = layout::interface_colors()[0];
        self.rec.log(
            layout::BAND,
            &rerun::Boxes3D::from_centers_and_half_sizes(
                dropped
                    .iter()
                    .map(|(f, l)| [0.5 * (f[0] + f[2]), *l, 0.5 * (f[1] + f[3])]),
                dropped
                    .iter()
                    .map(|(f, _)| [0.5 * (f[2] - f[0]), thickness, 0.5 * (f[3] - f[1])]),
            )
            .with_colors([rerun::Color::from_unmultiplied_rgba(
                colour[0], colour[1], colour[2], 160,
            )])
            .with_fill_mode(rerun::FillMode::Solid),
        )?;
        self.band_shown = true;
        Ok(())
    }

    fn log_sets(&mut self, f: &FrameMsg) -> RecResult {
        let k_max = self.set_paths.len().min(64);
        let mut flat: Vec<Vec<f32>> = vec![Vec::new(); k_max];
        for (p, &bits) in f.positions.iter().zip(&f.set_bits) {
            let mut b = bits;
            while b != 0 {
                let k = b.trailing_zeros() as usize;
                b &= b - 1;
                if k < k_max {
                    flat[k].extend_from_slice(p);
                }
            }
        }
        for (k, pts) in flat.into_iter().enumerate() {
            let batch = layout::vec3_batch(pts, rerun::Points3D::descriptor_positions());
            self.rec.log(self.set_paths[k].clone(), &batch)?;
        }
        Ok(())
    }

    /// The probes and gauges as labelled points (hover: the reading as a number), the loads as
    /// arrows: a load of `LoadPlace::reference` newtons drawn as long as the container is
    /// high.
    fn log_instruments(&mut self, r: &Readings) -> RecResult {
        let places = &self.info.instruments;
        let radius = rerun::Radius::new_ui_points(5.0);
        if !places.probes.is_empty() && r.probes.len() == places.probes.len() {
            let top = self.info.pressure_scale.max(f32::MIN_POSITIVE);
            let probes = rerun::Points3D::new(places.probes.iter().map(|p| p.at))
                .with_radii([radius])
                .with_colors(r.probes.iter().map(|&v| {
                    let [red, green, blue, alpha] = layout::viridis(v / top);
                    rerun::Color::from_unmultiplied_rgba(red, green, blue, alpha)
                }))
                .with_labels(
                    (places.probes.iter().zip(&r.probes))
                        .map(|(p, v)| format!("{}: {v:.0} Pa", p.name)),
                )
                .with_show_labels(true);
            let value = rerun::AnyValues::default().with_component_from_data(
                "pressure",
                Arc::new(Float32Array::from(r.probes.clone())),
            );
            self.log_with_values(layout::PROBES, &probes, &value)?;
        }
        if !places.gauges.is_empty() && r.gauges.len() == places.gauges.len() {
            let gauges = rerun::Points3D::new(
                (places.gauges.iter().zip(&r.gauges)).map(|(g, &h)| [g.foot[0], h, g.foot[2]]),
            )
            .with_radii([radius])
            .with_colors([rerun::Color::from_unmultiplied_rgba(255, 200, 40, 255)])
            .with_labels(
                (places.gauges.iter().zip(&r.gauges)).map(|(g, h)| format!("{}: {h:.4} m", g.name)),
            )
            .with_show_labels(true);
            let value = rerun::AnyValues::default()
                .with_component_from_data("height", Arc::new(Float32Array::from(r.gauges.clone())));
            self.log_with_values(layout::GAUGES, &gauges, &value)?;
        }
        if !places.loads.is_empty() && r.loads.len() == places.loads.len() {
            let c = self.info.container;
            let height = c.max.y - c.min.y;
            let arrows =
                rerun::Arrows3D::from_vectors((places.loads.iter().zip(&r.loads)).map(|(l, f)| {
                    let s = height / l.reference.max(f32::MIN_POSITIVE);
                    [f[0] * s, f[1] * s, f[2] * s]
                }))
                .with_origins(places.loads.iter().map(|l| l.centre))
                .with_colors([rerun::Color::from_unmultiplied_rgba(255, 120, 0, 255)])
                .with_labels(
                    (places.loads.iter().zip(&r.loads)).map(|(l, f)| {
                        format!("{}: ({:.3}, {:.3}, {:.3}) N", l.name, f[0], f[1], f[2])
                    }),
                )
                .with_show_labels(true);
            let component =
                |k: usize| Arc::new(Float32Array::from_iter_values(r.loads.iter().map(|f| f[k])));
            let value = rerun::AnyValues::default()
                .with_component_from_data("force_x", component(0))
                .with_component_from_data("force_y", component(1))
                .with_component_from_data("force_z", component(2));
            self.log_with_values(layout::LOADS, &arrows, &value)?;
        }
        Ok(())
    }

    fn log_forces(&mut self, forces: &[(String, [f32; 3], [f32; 3])]) -> RecResult {
        if forces.is_empty() {
            if self.forces_shown {
                self.rec.log(layout::FORCES, &rerun::Clear::flat())?;
                self.forces_shown = false;
            }
            return Ok(());
        }
        let s = self.opts.force_scale;
        self.rec.log(
            layout::FORCES,
            &rerun::Arrows3D::from_vectors(
                forces
                    .iter()
                    .map(|(_, _, a)| [a[0] * s, a[1] * s, a[2] * s]),
            )
            .with_origins(forces.iter().map(|(_, c, _)| *c))
            .with_labels(forces.iter().map(|(n, _, _)| n.clone()))
            .with_colors([rerun::Color::from_unmultiplied_rgba(255, 60, 60, 255)]),
        )?;
        self.forces_shown = true;
        Ok(())
    }
}
