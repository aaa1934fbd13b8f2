//! Turning a scenario into particles, a tool and the fixed model of a run.

use super::kernel::Kernel;
use super::particles::{flags, Particles};
use crate::material::Material;
use crate::scenario::{Body, Conduction, Face, Scenario, Shape, ToolKind};
use crate::tool::{box_mesh, grain_mesh, load_stl, wedge_mesh, TriMesh};
use glam::DVec3;
use std::path::Path;

/// A rigid tool: a mesh in its own frame, placed at `position`, moving at `velocity`; on a
/// compliant mount it is also lifted by the normal force (`deflection`, along +y).
#[derive(Debug, Clone)]
pub struct ToolState {
    pub mesh: TriMesh,
    pub position: DVec3,
    pub velocity: DVec3,
    /// Mount compliance in the depth direction (m/N); 0: rigid.
    pub compliance: f64,
    /// Time constant of the mount's spring and damper (s).
    pub mount_time: f64,
    /// Current lift of the tool off its nominal path (m).
    pub deflection: f64,
}

impl ToolState {
    /// Move the tool over a step of `dt` (s) under the force the workpiece puts on it
    /// (`force`, N; the whole tool's, after any plane-strain width scaling). A rigid mount
    /// follows its path exactly; a compliant one (a spring k = 1/compliance and a damper
    /// c = k · mount_time in series with the tool, massless: c u' + k u = F_y) relaxes the lift
    /// u towards compliance · F_y, integrated exactly over the step (docs/physics.md, mount
    /// compliance).
    /// Returns the lift's change over the step (m; 0 on a rigid mount), for the work the
    /// tool does through it.
    pub fn advance(&mut self, dt: f64, force: DVec3) -> f64 {
        self.position += self.velocity * dt;
        if self.compliance == 0.0 {
            return 0.0;
        }
        let target = self.compliance * force.y;
        let next = target + (self.deflection - target) * (-dt / self.mount_time).exp();
        let lift = next - self.deflection;
        self.position.y += lift;
        self.deflection = next;
        lift
    }
}

/// Everything about a run that does not change from step to step.
#[derive(Debug, Clone)]
pub struct Model {
    pub dim: u32,
    pub spacing: f64,
    pub kernel: Kernel,
    pub material: Material,
    pub tool: Option<ToolState>,
    /// Multiplier from per-metre plane-strain forces to forces (m); 1 in 3-D.
    pub force_scale: f64,
    pub end_time: f64,
    pub max_steps: u64,
    /// Particles beyond this box have left the domain.
    pub domain: (DVec3, DVec3),
    /// Height of the uncut surface (m).
    pub surface_y: f64,
    pub depth_of_cut: f64,
    /// Width of the cut across the cutting direction (m).
    pub cut_width: f64,
    pub scenario: Scenario,
}

#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("tool.mesh: {0}")]
    Mesh(String),
    #[error("{0}")]
    Tool(String),
}

/// Build the particles and the model of a scenario. `base_dir` resolves relative mesh paths.
pub fn build(s: &Scenario, base_dir: &Path) -> Result<(Particles, Model), SetupError> {
    build_with_grain(s, base_dir).map(|(p, m, _)| (p, m))
}

/// [`build`], also handing back the imported grain when the tool is made from a grain
/// measurement (for its descriptors: footprint, contact length), so that nothing imports it twice.
pub fn build_with_grain(
    s: &Scenario,
    base_dir: &Path,
) -> Result<(Particles, Model, Option<crate::tool::grain::Grain>), SetupError> {
    let dim = if s.is_3d() { 3 } else { 2 };
    let dx = s.workpiece.spacing;
    let mut material = Material::from_scenario(
        &s.material,
        s.solver.mass_scaling,
        s.solver.time_scaling,
        s.workpiece.initial_temperature,
    );
    material.damage.resolve_band_width(s.solver.h_over_dx * dx);
    let kernel = Kernel::new(s.solver.kernel, s.solver.h_over_dx * dx, dim);
    let mut particles = Particles::default();
    let t0 = s.workpiece.initial_temperature;
    let mut bodies = vec![s.workpiece.body()];
    bodies.extend(s.extra_bodies.iter().cloned());
    for (bi, body) in bodies.iter().enumerate() {
        fill_body(&mut particles, bi as u16, body, dim, dx, material.rho0, t0);
    }
    let (lo, hi) = bounds(&particles);
    let wp = s.workpiece.body();
    let surface_y = match wp.shape {
        Shape::Box => wp.origin[1] + filled_extent(wp.size[1], dx),
        _ => hi.y,
    };
    let plane_width = s.workpiece.width.unwrap_or(1.0);
    let doc = s.kinematics.depth_of_cut;
    let speed = s.kinematics.cutting_speed * s.solver.time_scaling;
    let query_radius = 4.0 * dx;
    let mut grain = None;
    let tool = match &s.tool {
        None => None,
        Some(t) => {
            let height = t.height.unwrap_or_else(|| (hi.y - lo.y).max(3.0 * doc));
            let length = t.length.unwrap_or(hi.y - lo.y);
            let mesh = match t.kind {
                ToolKind::Wedge => wedge_mesh(
                    t.rake_angle_deg.to_radians(),
                    t.clearance_angle_deg.to_radians(),
                    t.worn_edge_radius(s.kinematics.cut_length_before),
                    height,
                    length,
                    if dim == 2 {
                        t.width.unwrap_or(plane_width).max(8.0 * dx)
                    } else {
                        t.width.unwrap_or(hi.z - lo.z + 4.0 * dx)
                    },
                    query_radius,
                )
                .map_err(|e| SetupError::Tool(format!("tool: cannot build the wedge: {e}")))?,
                ToolKind::Grain => grain_mesh(
                    t.flat_length,
                    t.flat_width,
                    t.rake_angle_deg.to_radians(),
                    t.flank_angle_deg.to_radians(),
                    t.height.unwrap_or(10e-6),
                    query_radius,
                )
                .map_err(|e| SetupError::Tool(format!("tool: cannot build the grain: {e}")))?,
                ToolKind::Box => box_mesh(
                    DVec3::from_array(t.box_min),
                    DVec3::from_array(t.box_max),
                    query_radius,
                ),
                ToolKind::Mesh => {
                    let path = base_dir.join(t.mesh.as_deref().unwrap_or_default());
                    match scenario_grain(t, base_dir) {
                        Some(g) => {
                            let g = g.map_err(SetupError::Mesh)?;
                            let mesh =
                                TriMesh::new(g.vertices.clone(), g.triangles.clone(), query_radius)
                                    .map_err(|e| {
                                        SetupError::Mesh(format!("{}: {e}", path.display()))
                                    })?;
                            grain = Some(g);
                            mesh
                        }
                        None => {
                            load_stl(&path, t.mesh_scale, query_radius).map_err(SetupError::Mesh)?
                        }
                    }
                }
            };
            let position = if t.kind == ToolKind::Box {
                DVec3::ZERO
            } else {
                let (mlo, mhi) = mesh.bounds();
                let gap = s.start_gap();
                let y = surface_y - doc - mlo.y;
                // A mesh tool (a measured grain, an STL) is placed by its footprint, the part
                // of it the top particles can touch (below their centres plus the contact
                // offset; the box's surface by default): a measured grain's tip need not lie at
                // the middle of its bounds across the cut, and its widest part, which leads,
                // may lie above the surface, where it would only add idle travel. A made tool
                // is placed by its bounds (it is symmetric across the cut).
                let reach_y = hi.y + s.contact.offset * dx;
                let footprint = (t.kind == ToolKind::Mesh)
                    .then(|| footprint_bounds(&mesh, y, reach_y))
                    .flatten();
                let lead_x = footprint.map_or(mlo.x, |(flo, _)| flo.x);
                let z = if dim == 3 {
                    let mesh_centre =
                        footprint.map_or(0.5 * (mlo.z + mhi.z), |(flo, fhi)| 0.5 * (flo.z + fhi.z));
                    0.5 * (lo.z + hi.z) - mesh_centre
                } else {
                    0.0
                };
                DVec3::new(hi.x + 0.5 * dx + gap - lead_x, y, z)
            };
            let duration = match (s.kinematics.end_time, s.kinematics.travel) {
                (Some(t), _) => t,
                (None, Some(travel)) => travel / speed,
                (None, None) => unreachable!("validated: end_time or travel"),
            };
            Some(ToolState {
                mesh,
                position,
                velocity: DVec3::new(-speed, 0.0, 0.0),
                compliance: t.compliance,
                mount_time: if t.mount_time_constant > 0.0 {
                    t.mount_time_constant
                } else {
                    0.02 * duration
                },
                deflection: 0.0,
            })
        }
    };
    let end_time = match (s.kinematics.end_time, s.kinematics.travel) {
        (Some(t), _) => t,
        (None, Some(travel)) => travel / speed,
        (None, None) => unreachable!("validated: end_time or travel"),
    };
    let ext = (hi - lo).max_element();
    let mut dlo = lo - DVec3::splat(ext);
    let mut dhi = hi + DVec3::splat(ext);
    if let Some(t) = &tool {
        let travel = t.velocity * end_time;
        let (mlo, mhi) = t.mesh.bounds();
        dlo = dlo.min(t.position + mlo + travel.min(DVec3::ZERO) - DVec3::splat(ext));
        dhi = dhi.max(t.position + mhi + travel.max(DVec3::ZERO) + DVec3::splat(ext));
    }
    let cut_width = if dim == 2 {
        plane_width
    } else {
        s.tool.as_ref().map_or(hi.z - lo.z, |t| {
            t.width.unwrap_or(if t.kind == ToolKind::Grain {
                t.flat_width
            } else {
                hi.z - lo.z
            })
        })
    };
    if s.thermal.enabled && s.thermal.conduction == Conduction::None && !s.solver.mechanics {
        return Err(SetupError::Tool(
            "thermal.conduction = none with solver.mechanics = false leaves nothing to simulate"
                .into(),
        ));
    }
    Ok((
        particles,
        Model {
            dim,
            spacing: dx,
            kernel,
            material,
            tool,
            force_scale: if dim == 2 { plane_width } else { 1.0 },
            end_time,
            max_steps: s.solver.max_steps,
            domain: (dlo, dhi),
            surface_y,
            depth_of_cut: doc,
            cut_width,
            scenario: s.clone(),
        },
        grain,
    ))
}

/// The bounds (mesh frame, m) of the tool's footprint: its section below the surface
/// `surface_y` with the mesh lowered to height `y`, from the vertices under the surface and the
/// points where edges cross it. `None` when nothing of the tool reaches below the surface.
fn footprint_bounds(mesh: &TriMesh, y: f64, surface_y: f64) -> Option<(DVec3, DVec3)> {
    let mut range: Option<(DVec3, DVec3)> = None;
    let mut take = |p: DVec3| {
        range = Some(range.map_or((p, p), |(a, b)| (a.min(p), b.max(p))));
    };
    let below = |v: DVec3| v.y + y < surface_y;
    for tri in &mesh.triangles {
        for k in 0..3 {
            let a = mesh.vertices[tri[k] as usize];
            let b = mesh.vertices[tri[(k + 1) % 3] as usize];
            if below(a) {
                take(a);
            }
            if below(a) != below(b) {
                let f = (surface_y - y - a.y) / (b.y - a.y);
                take(a + f * (b - a));
            }
        }
    }
    range
}

fn bounds(p: &Particles) -> (DVec3, DVec3) {
    let mut lo = DVec3::splat(f64::INFINITY);
    let mut hi = DVec3::splat(f64::NEG_INFINITY);
    for x in &p.x {
        lo = lo.min(*x);
        hi = hi.max(*x);
    }
    (lo, hi)
}

/// Fill a body with particles on a square (cubic) lattice of spacing dx.
/// Rows of particles a box of extent `e` gets at spacing `dx` (the nearest whole number, at
/// least one).
fn box_rows(e: f64, dx: f64) -> usize {
    ((e / dx).round() as usize).max(1)
}

/// The extent the rows of a box of nominal extent `e` fill (each particle stands for a cell of
/// `dx`): the nominal one where it is a whole number of spacings, else up to half a spacing
/// more or less. The tool's depth of cut is measured from the filled surface: from the nominal
/// one, a 2 µm cut of a 9.6 µm high block at 1 µm spacing (ten rows) was 2.4 µm deep.
pub fn filled_extent(e: f64, dx: f64) -> f64 {
    let filled = box_rows(e, dx) as f64 * dx;
    if (filled - e).abs() <= 1e-9 * e.abs() {
        e
    } else {
        filled
    }
}

fn fill_body(p: &mut Particles, bi: u16, b: &Body, dim: u32, dx: f64, rho: f64, t0: f64) {
    let o = DVec3::from_array(b.origin);
    let mass = rho * dx.powi(dim as i32);
    let v = DVec3::from_array(b.velocity);
    let v = if dim == 2 { v.with_z(0.0) } else { v };
    let mut pts = Vec::new();
    match b.shape {
        Shape::Box => {
            let n = |e: f64| box_rows(e, dx);
            let (nx, ny) = (n(b.size[0]), n(b.size[1]));
            let nz = if dim == 3 { n(b.size[2]) } else { 1 };
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let z = if dim == 3 {
                            o.z + (k as f64 + 0.5) * dx
                        } else {
                            0.0
                        };
                        pts.push(DVec3::new(
                            o.x + (i as f64 + 0.5) * dx,
                            o.y + (j as f64 + 0.5) * dx,
                            z,
                        ));
                    }
                }
            }
        }
        Shape::Annulus => {
            let n = (b.outer_radius / dx).ceil() as i64 + 1;
            for j in -n..=n {
                for i in -n..=n {
                    let d = DVec3::new((i as f64) * dx, (j as f64) * dx, 0.0);
                    let r = d.length();
                    if r <= b.outer_radius && r >= b.inner_radius {
                        pts.push(DVec3::new(o.x + d.x, o.y + d.y, 0.0));
                    }
                }
            }
        }
        Shape::Cylinder => {
            let n = (b.outer_radius / dx).ceil() as i64 + 1;
            let ny = ((b.size[1] / dx).round() as usize).max(1);
            for j in 0..ny {
                for k in -n..=n {
                    for i in -n..=n {
                        let (ox, oz) = ((i as f64 + 0.5) * dx, (k as f64 + 0.5) * dx);
                        let r = (ox * ox + oz * oz).sqrt();
                        if r <= b.outer_radius && r >= b.inner_radius {
                            pts.push(DVec3::new(o.x + ox, o.y + (j as f64 + 0.5) * dx, o.z + oz));
                        }
                    }
                }
            }
        }
    }
    let (lo, hi) = pts.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(l, h), x| (l.min(*x), h.max(*x)),
    );
    let band = (b.fixed_layers as f64 - 0.5) * dx;
    let on_face = |x: DVec3, f: Face| match f {
        Face::Left => x.x <= lo.x + band,
        Face::Right => x.x >= hi.x - band,
        Face::Bottom => x.y <= lo.y + band,
        Face::Top => x.y >= hi.y - band,
        Face::Back => dim == 3 && x.z <= lo.z + band,
        Face::Front => dim == 3 && x.z >= hi.z - band,
    };
    for x in pts {
        let mut f = if dim == 2 { flags::FIX_Z } else { 0 };
        if b.fixed_faces.iter().any(|&face| on_face(x, face)) {
            f |= flags::FIX_ALL;
        }
        if b.fixed_temperature_faces
            .iter()
            .any(|&face| on_face(x, face))
        {
            f |= flags::FIX_T;
        }
        let vel = if f & flags::FIX_ALL == flags::FIX_ALL {
            DVec3::ZERO
        } else {
            v
        };
        p.push(bi, x, vel, mass, rho, t0, f);
    }
}

/// The grain a mesh tool is made from, when `tool.mesh` names a measurement or a built-in grain
/// (None for an STL mesh).
pub fn scenario_grain(
    t: &crate::scenario::Tool,
    base_dir: &Path,
) -> Option<Result<crate::tool::grain::Grain, String>> {
    let spec = t.mesh.as_deref().unwrap_or_default();
    let path = base_dir.join(spec);
    if spec.starts_with("builtin:") {
        Some(crate::tool::grain::import_builtin(spec, &grain_options(t)))
    } else if crate::tool::grain::is_measurement(&path) {
        Some(crate::tool::grain::import(&path, &grain_options(t)))
    } else {
        None
    }
}

/// How a scenario's grain measurement becomes its tool.
pub fn grain_options(t: &crate::scenario::Tool) -> crate::tool::grain::ImportOptions {
    crate::tool::grain::ImportOptions {
        crop_depth: t.grain_crop_depth,
        triangles: t.grain_triangles,
        smooth: t.grain_smooth,
        tilt: t.grain_tilt_deg.to_radians(),
        fill_holes: true,
        cut_direction: crate::tool::grain::CutDirection::parse(&t.grain_cut_direction)
            .unwrap_or(crate::tool::grain::CutDirection::PlusY),
        unit: t.mesh_scale,
    }
}

#[cfg(test)]
mod wear_tests {
    fn tool_vertices(sets: &[&str]) -> Vec<glam::DVec3> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let l = crate::scenario::load("silk-orthogonal", &sets).unwrap();
        let (_, m) = super::build(&l.scenario, &l.base_dir).unwrap();
        m.tool.unwrap().mesh.vertices
    }

    /// A measured grain's footprint is centred across the workpiece, whatever its width, and
    /// starts one start gap in front of it: the built-in grain's tip lies 8.7 um off the middle
    /// of its bounds, so a 14 um wide block once left it beside the workpiece (a run of zero
    /// forces) and a 32 um one cut 1.2 um from the fixed front face; and its widest part, above
    /// the surface, leads the footprint by 2.4 um at 200 nm, travel that once touched nothing.
    #[test]
    fn a_measured_grain_cuts_in_the_middle_of_the_workpiece_from_one_gap_in_front() {
        for (width, gap) in [(14e-6, None), (32e-6, Some(5e-7))] {
            let mut sets = vec![
                "workpiece.spacing=1e-6".to_string(),
                format!("workpiece.size=[28e-6, 3e-6, {width:e}]"),
                "kinematics.depth_of_cut=2e-7".to_string(),
            ];
            if let Some(g) = gap {
                sets.push(format!("kinematics.start_gap={g:e}"));
            }
            let l = crate::scenario::load("grain-scratch", &sets).unwrap();
            let (p, m) = super::build(&l.scenario, &l.base_dir).unwrap();
            let t = m.tool.unwrap();
            let (flo, fhi) = super::footprint_bounds(&t.mesh, t.position.y, m.surface_y)
                .expect("the grain reaches below the surface");
            let (a, b) = (flo.z + t.position.z, fhi.z + t.position.z);
            let mid = 0.5 * width;
            assert!(
                (0.5 * (a + b) - mid).abs() < 1e-9,
                "width {width:e}: footprint z = {a:e} to {b:e} m, workpiece middle {mid:e} m"
            );
            assert!(a > 0.0 && b < width, "width {width:e}: {a:e} to {b:e} m");
            // The footprint's leading point is one start gap in front of the +x face (half a
            // spacing beyond the last particle centres), and the grain's bounds lead it.
            let face = super::bounds(&p).1.x + 0.5e-6;
            let lead = flo.x + t.position.x;
            assert!(
                (lead - face - gap.unwrap_or(1e-6)).abs() < 1e-12,
                "footprint leads at {lead:e} m, face {face:e} m"
            );
            assert!(t.mesh.bounds().0.x + t.position.x < lead - 2e-6);
            // The lowest point is in the footprint and at the depth of cut.
            let low = t
                .mesh
                .vertices
                .iter()
                .map(|v| *v + t.position)
                .min_by(|p, q| p.y.total_cmp(&q.y))
                .unwrap();
            assert!(
                low.z >= a && low.z <= b,
                "tip z {:e} outside the footprint",
                low.z
            );
            assert!((m.surface_y - low.y - 2e-7).abs() < 1e-12);
        }
    }

    /// A made tool is still placed by its bounds: its leading point is one start gap in front.
    #[test]
    fn a_made_tool_leads_by_its_bounds() {
        let l = crate::scenario::load("silicon-scratch", &[]).unwrap();
        let (p, m) = super::build(&l.scenario, &l.base_dir).unwrap();
        let t = m.tool.unwrap();
        let face = super::bounds(&p).1.x + 0.5 * m.spacing;
        let gap = l.scenario.kinematics.start_gap.unwrap_or(m.spacing);
        let lead = t.mesh.bounds().0.x + t.position.x;
        assert!(
            (lead - face - gap).abs() < 1e-12,
            "{lead:e} {face:e} {gap:e}"
        );
    }

    /// Tool wear is the edge radius grown by rate × cut length: no wear is the new tool bit for
    /// bit whatever the cut length, and a worn tool is the tool built with that radius.
    #[test]
    fn a_worn_edge_is_the_edge_of_the_grown_radius_and_no_wear_is_the_new_tool() {
        let new = tool_vertices(&[]);
        assert_eq!(tool_vertices(&["kinematics.cut_length_before=0.05"]), new);
        let (r0, rate, length) = (0.0, 1e-5, 0.05);
        let l = crate::scenario::load("silk-orthogonal", &[]).unwrap();
        let r0 = l.scenario.tool.as_ref().map_or(r0, |t| t.edge_radius);
        let worn = r0 + rate * length;
        let w = tool_vertices(&[
            &format!("tool.edge_radius_wear={rate:?}"),
            &format!("kinematics.cut_length_before={length:?}"),
        ]);
        assert_eq!(w, tool_vertices(&[&format!("tool.edge_radius={worn:?}")]));
        assert_ne!(w, new, "wear did not change the tool");
    }

    #[test]
    fn non_physical_wear_is_refused_naming_the_field() {
        for (sets, field) in [
            (
                &["tool.edge_radius_wear=-1e-6"][..],
                "tool.edge_radius_wear",
            ),
            (
                &["kinematics.cut_length_before=-1"],
                "kinematics.cut_length_before",
            ),
            (
                &[
                    "tool.edge_radius_wear=1e-4",
                    "kinematics.cut_length_before=10",
                ],
                "tool.edge_radius_wear",
            ),
        ] {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            let e = crate::scenario::load("silk-orthogonal", &sets)
                .err()
                .unwrap_or_else(|| panic!("{sets:?} accepted"))
                .to_string();
            assert!(e.contains(field), "{sets:?}: {e}");
        }
        let e = match crate::scenario::load("grain-scratch", &["tool.edge_radius_wear=1e-6".into()])
        {
            Ok(_) => panic!("wear on a grain accepted"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains("wedge"), "{e}");
    }
}

#[cfg(test)]
mod surface_tests {
    /// The depth of cut is measured from the particles' surface (the top row's centre plus half
    /// a spacing), whatever the block's height in spacings: 9.6 µm at 1 µm fills ten rows (a
    /// surface at 10 µm), at 0.9 µm eleven (9.9 µm), at 0.8 µm twelve (9.6 µm exactly).
    #[test]
    fn the_tool_cuts_its_depth_below_the_particles_surface() {
        for (dx, top) in [
            (1e-6, 10e-6),
            (0.9e-6, 9.9e-6),
            (0.8e-6, 9.6e-6),
            (0.5e-6, 9.5e-6),
        ] {
            let sets = vec![
                format!("workpiece.spacing={dx:e}"),
                "kinematics.depth_of_cut=2e-6".to_string(),
            ];
            let l = crate::scenario::load("silk-orthogonal", &sets).unwrap();
            let (p, m) = super::build(&l.scenario, &l.base_dir).unwrap();
            let hi = p.x.iter().map(|x| x.y).fold(f64::MIN, f64::max);
            assert!(
                (hi + 0.5 * dx - top).abs() < 1e-12,
                "dx {dx}: top row at {hi}"
            );
            assert!(
                (m.surface_y - top).abs() < 1e-12,
                "dx {dx}: surface {}",
                m.surface_y
            );
            let t = m.tool.unwrap();
            let tip = t
                .mesh
                .vertices
                .iter()
                .map(|v| v.y + t.position.y)
                .fold(f64::MAX, f64::min);
            assert!(
                (top - tip - 2e-6).abs() < 1e-12,
                "dx {dx}: the tip is {} below the surface",
                top - tip
            );
        }
    }
}

#[cfg(test)]
mod mount_tests {
    use super::ToolState;
    use glam::DVec3;

    /// A compliant mount relaxes the tool's lift to compliance × F_y with the mount's time
    /// constant, exactly (an exponential over each step); a rigid one follows its path exactly.
    #[test]
    fn a_compliant_mount_lifts_the_tool_by_compliance_times_the_normal_force() {
        let mut t = ToolState {
            mesh: crate::tool::box_mesh(DVec3::ZERO, DVec3::ONE, 0.1),
            position: DVec3::ZERO,
            velocity: DVec3::new(-1.0, 0.0, 0.0),
            compliance: 2e-3,
            mount_time: 1e-6,
            deflection: 0.0,
        };
        let f = DVec3::new(1e-3, 5e-4, 0.0);
        let mut lifted = 0.0;
        for _ in 0..1000 {
            lifted += t.advance(1e-9, f);
        }
        // After one time constant: 1 - 1/e of the static lift 1e-6 m.
        let expected = 2e-3 * 5e-4 * (1.0 - (-1.0f64).exp());
        assert!(
            (t.deflection / expected - 1.0).abs() < 1e-9,
            "{}",
            t.deflection
        );
        assert!((t.position.y - lifted).abs() < 1e-18);
        assert!((t.position.x + 1e-6).abs() < 1e-15);
        let mut rigid = t.clone();
        rigid.compliance = 0.0;
        let y = rigid.position.y;
        assert_eq!(rigid.advance(1e-9, f), 0.0);
        assert_eq!(rigid.position.y, y);
    }
}
