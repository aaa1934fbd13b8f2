//! The TOML schema of a scenario: the single description of a run.
//!
//! Every field is documented in `docs/scenario.md` with its unit and default.
//! All quantities are SI (m, s, kg, Pa, K) unless the field name says otherwise
//! (`*_deg` fields are in degrees).

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name used in output file names and reports.
    #[serde(default = "default_name")]
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub workpiece: Workpiece,
    /// Further bodies of the same material (impact tests, ring collisions).
    #[serde(default)]
    pub extra_bodies: Vec<Body>,
    pub material: Material,
    #[serde(default)]
    pub tool: Option<Tool>,
    #[serde(default)]
    pub kinematics: Kinematics,
    #[serde(default)]
    pub contact: Contact,
    #[serde(default)]
    pub thermal: Thermal,
    #[serde(default)]
    pub solver: Solver,
    #[serde(default)]
    pub output: Output,
}

impl Scenario {
    /// The gap between the tool and the workpiece at t = 0 (m): `kinematics.start_gap`, else
    /// one spacing.
    pub fn start_gap(&self) -> f64 {
        self.kinematics.start_gap.unwrap_or(self.workpiece.spacing)
    }
}

fn default_name() -> String {
    "scenario".into()
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Dimension {
    #[default]
    PlaneStrain,
    #[serde(rename = "3d")]
    ThreeD,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Shape {
    /// Axis-aligned box from `origin` with extent `size`.
    #[default]
    Box,
    /// Ring (2-D) centred at `origin` with `inner_radius`, `outer_radius`.
    Annulus,
    /// Cylinder (3-D) with its axis along +y, base centre at `origin`, `outer_radius`, height `size[1]`.
    Cylinder,
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Face {
    Left,
    Right,
    Bottom,
    Top,
    Front,
    Back,
}

/// The workpiece: a body plus the fields that hold for every body of the run.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Workpiece {
    #[serde(default)]
    pub dimension: Dimension,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Out-of-plane width used to turn plane-strain forces per metre into forces (m).
    #[serde(default)]
    pub width: Option<f64>,
    /// Initial temperature (K).
    #[serde(default = "default_temperature")]
    pub initial_temperature: f64,
    #[serde(default)]
    pub shape: Shape,
    #[serde(default)]
    pub origin: [f64; 3],
    #[serde(default)]
    pub size: [f64; 3],
    #[serde(default)]
    pub inner_radius: f64,
    #[serde(default)]
    pub outer_radius: f64,
    #[serde(default)]
    pub velocity: [f64; 3],
    #[serde(default)]
    pub fixed_faces: Vec<Face>,
    #[serde(default)]
    pub fixed_temperature_faces: Vec<Face>,
    #[serde(default = "default_fixed_layers")]
    pub fixed_layers: usize,
}

impl Workpiece {
    /// The workpiece's own body (shape, placement, boundary conditions).
    pub fn body(&self) -> Body {
        Body {
            shape: self.shape,
            origin: self.origin,
            size: self.size,
            inner_radius: self.inner_radius,
            outer_radius: self.outer_radius,
            velocity: self.velocity,
            fixed_faces: self.fixed_faces.clone(),
            fixed_temperature_faces: self.fixed_temperature_faces.clone(),
            fixed_layers: self.fixed_layers,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Body {
    #[serde(default)]
    pub shape: Shape,
    /// Lower corner of a box, centre of an annulus, base centre of a cylinder (m).
    #[serde(default)]
    pub origin: [f64; 3],
    /// Extent of a box (m); for a cylinder `size[1]` is its length. In plane strain `size[2]` is ignored.
    #[serde(default)]
    pub size: [f64; 3],
    #[serde(default)]
    pub inner_radius: f64,
    #[serde(default)]
    pub outer_radius: f64,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Faces held fixed (zero velocity): any of left, right, bottom, top, front, back.
    #[serde(default)]
    pub fixed_faces: Vec<Face>,
    /// Faces held at the initial temperature.
    #[serde(default)]
    pub fixed_temperature_faces: Vec<Face>,
    /// Number of particle layers a fixed face holds.
    #[serde(default = "default_fixed_layers")]
    pub fixed_layers: usize,
}

fn default_fixed_layers() -> usize {
    3
}
fn default_temperature() -> f64 {
    293.15
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Law {
    Elastic,
    #[default]
    Bilinear,
    CowperSymonds,
    JohnsonCook,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Material {
    #[serde(default)]
    pub name: String,
    /// Density (kg/m^3).
    pub density: f64,
    /// Young's modulus (Pa) at the reference temperature; see `elastic_temperature` for E(T).
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub law: Law,
    #[serde(default)]
    pub bilinear: Option<Bilinear>,
    #[serde(default)]
    pub cs: Option<CowperSymonds>,
    #[serde(default)]
    pub jc: Option<JohnsonCook>,
    #[serde(default)]
    pub eos: Eos,
    #[serde(default)]
    pub damage: Damage,
    /// Young's modulus against temperature; omitted: constant.
    #[serde(default)]
    pub elastic_temperature: Option<Property>,
    /// Specific heat c_p (J/(kg K)).
    #[serde(default = "default_cp")]
    pub specific_heat: Property,
    /// Thermal conductivity (W/(m K)).
    #[serde(default = "default_k")]
    pub conductivity: Property,
    /// Isotropic thermal expansion: the secant coefficient alpha(T) from the initial
    /// temperature (1/K), so that the free thermal strain is alpha(T) (T - T0); omitted: none.
    #[serde(default)]
    pub thermal_expansion: Option<Property>,
    /// Melting with a latent heat of fusion, absorbed over a melting range; omitted: none.
    #[serde(default)]
    pub melting: Option<Melting>,
}

/// Solid-liquid transition: the latent heat is taken up between `temperature - range / 2` and
/// `temperature + range / 2` (an apparent heat capacity, integrated exactly over each step).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Melting {
    /// Melting temperature (K).
    pub temperature: f64,
    /// Latent heat of fusion (J/kg).
    pub latent_heat: f64,
    /// Width of the melting range (K).
    #[serde(default = "default_melting_range")]
    pub range: f64,
}

fn default_melting_range() -> f64 {
    20.0
}

fn default_cp() -> Property {
    Property::Constant { value: 1000.0 }
}
fn default_k() -> Property {
    Property::Constant { value: 1.0 }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Bilinear {
    /// Quasi-static yield stress (Pa).
    pub yield_stress: f64,
    /// Tangent modulus E_tan (Pa), 0 <= E_tan < E.
    #[serde(default)]
    pub tangent_modulus: f64,
    /// Hardening parameter: 0 kinematic, 1 isotropic.
    #[serde(default)]
    pub beta: f64,
    /// Thermal softening slope β (1/K): the yield stress times 1 − (β (T − T_r))^m above T_r,
    /// Johnson & Cook's (1983) temperature term with β = 1/(T_m − T_r). 0: none (needs
    /// `thermal.enabled` for the temperature to change).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub thermal_softening: f64,
    /// The softening's exponent m (-); 1: linear in temperature.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub softening_exponent: f64,
    /// The softening's reference temperature T_r (K), below which the yield stress is whole.
    #[serde(default = "default_tref", skip_serializing_if = "is_room")]
    pub softening_reference_temperature: f64,
}

impl Bilinear {
    /// A bilinear law without thermal softening.
    pub fn new(yield_stress: f64, tangent_modulus: f64, beta: f64) -> Self {
        Self {
            yield_stress,
            tangent_modulus,
            beta,
            thermal_softening: 0.0,
            softening_exponent: 1.0,
            softening_reference_temperature: default_tref(),
        }
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}
fn is_one(v: &f64) -> bool {
    *v == 1.0
}
fn is_room(v: &f64) -> bool {
    *v == default_tref()
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CowperSymonds {
    /// Exponent p (-).
    pub p: f64,
    /// Rate constant D (1/s).
    pub d: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct JohnsonCook {
    /// A (Pa).
    pub a: f64,
    /// B (Pa).
    pub b: f64,
    pub n: f64,
    pub c: f64,
    pub m: f64,
    /// Reference strain rate (1/s).
    #[serde(default = "one")]
    pub reference_strain_rate: f64,
    /// Reference temperature (K).
    #[serde(default = "default_tref")]
    pub reference_temperature: f64,
    /// Melting temperature (K).
    pub melting_temperature: f64,
}

fn one() -> f64 {
    1.0
}
fn default_tref() -> f64 {
    293.15
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Eos {
    /// p = K (rho/rho0 - 1)
    #[default]
    Linear,
    /// Mie-Grüneisen with linear Us-up Hugoniot.
    MieGruneisen {
        /// Bulk sound speed c0 (m/s).
        c0: f64,
        /// Slope s of Us = c0 + s up.
        s: f64,
        /// Grüneisen coefficient.
        gamma0: f64,
    },
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Damage {
    #[default]
    None,
    /// Particles fail at a fixed equivalent plastic strain.
    FailureStrain { failure_strain: f64 },
    /// Johnson-Cook cumulative damage, fracture strain from d1..d5.
    JohnsonCook {
        d1: f64,
        d2: f64,
        d3: f64,
        #[serde(default)]
        d4: f64,
        #[serde(default)]
        d5: f64,
    },
    /// Brittle failure when the largest principal stress exceeds the tensile strength (Pa).
    Tensile { tensile_strength: f64 },
    /// Regularised brittle fracture (crack band): softening from the tensile strength (Pa)
    /// with the fracture energy of the toughness K_IC (Pa m^0.5) over a band of `band_width`
    /// (m, default the smoothing length h); cracks close under compression and keep a
    /// frictional strength `residual_friction` times the pressure.
    Brittle {
        tensile_strength: f64,
        fracture_toughness: f64,
        #[serde(default = "default_residual_friction")]
        residual_friction: f64,
        #[serde(default)]
        band_width: Option<f64>,
    },
}

fn default_residual_friction() -> f64 {
    0.5
}

/// A material property against temperature T (K).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "form", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Property {
    Constant {
        value: f64,
    },
    /// a - b T exp(-c / T)  (seed 001 Table 2, Young's modulus of Si <100>)
    ExpDecay {
        a: f64,
        b: f64,
        c: f64,
    },
    /// a (T + offset)^b  (seed 001 Table 2, specific heat)
    Power {
        a: f64,
        b: f64,
        #[serde(default)]
        offset: f64,
    },
    /// a ln(T + offset) + b  (seed 001 Table 2, conductivity)
    Logarithmic {
        a: f64,
        b: f64,
        #[serde(default)]
        offset: f64,
    },
    /// Piecewise linear through (T, value) points, constant outside.
    Table {
        points: Vec<[f64; 2]>,
    },
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ToolKind {
    /// Orthogonal cutting wedge: rake face, clearance face and a round edge, extruded over `width`.
    #[default]
    Wedge,
    /// Parametric grain: a truncated pyramid pointing down (-y), cutting along -x.
    Grain,
    /// Rigid box from `box_min` to `box_max` (walls, platens).
    Box,
    /// A triangle mesh from a file (`.stl`).
    Mesh,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Tool {
    #[serde(default)]
    pub kind: ToolKind,
    #[serde(default)]
    pub rake_angle_deg: f64,
    #[serde(default = "default_clearance")]
    pub clearance_angle_deg: f64,
    /// Cutting-edge radius (m) of the new tool.
    #[serde(default)]
    pub edge_radius: f64,
    /// Tool wear: growth of the edge radius per metre of cut length (m/m); the edge radius of
    /// a cut is edge_radius + edge_radius_wear · kinematics.cut_length_before. 0: no wear.
    #[serde(default)]
    pub edge_radius_wear: f64,
    /// Compliance of the tool mount in the depth direction (m/N): the tool is held by a spring
    /// of stiffness 1/compliance (and a damper, `mount_time_constant`) in series, so that the
    /// normal force lifts it and the real depth of cut falls under load. 0: a rigid mount.
    #[serde(default)]
    pub compliance: f64,
    /// Time constant c/k of the mount's spring and damper (s); 0: two per cent of the cut's
    /// duration (travel / cutting speed).
    #[serde(default)]
    pub mount_time_constant: f64,
    /// Tool width across the cut (m); plane strain: defaults to the workpiece width.
    #[serde(default)]
    pub width: Option<f64>,
    /// Height of the rake face above the cutting edge (m); default 2x the workpiece height.
    #[serde(default)]
    pub height: Option<f64>,
    /// Length of the clearance face behind the edge (m); default: the workpiece height.
    #[serde(default)]
    pub length: Option<f64>,
    /// Grain: width of the flat tip across the cut (m).
    #[serde(default)]
    pub flat_width: f64,
    /// Grain: length of the flat tip along the cut (m).
    #[serde(default)]
    pub flat_length: f64,
    /// Grain: flank angle from the vertical (deg).
    #[serde(default = "default_flank")]
    pub flank_angle_deg: f64,
    /// Box tool corners (m).
    #[serde(default)]
    pub box_min: [f64; 3],
    #[serde(default)]
    pub box_max: [f64; 3],
    /// Mesh file, relative to the scenario file.
    #[serde(default)]
    pub mesh: Option<String>,
    /// Scale applied to mesh coordinates (mesh unit in metres); for point clouds, metres per
    /// file unit.
    #[serde(default = "one")]
    pub mesh_scale: f64,
    /// Imported grain (`mesh` is a .al3d, .xyz, .txt, .csv or .ply measurement): the depth
    /// below the tip that is kept as the tool (m).
    #[serde(default = "default_grain_crop")]
    pub grain_crop_depth: f64,
    /// Imported grain: most triangles of the closed mesh.
    #[serde(default = "default_grain_triangles")]
    pub grain_triangles: usize,
    /// Imported grain: the measurement axis the tool moves along (x, -x, y, -y).
    #[serde(default = "default_grain_direction")]
    pub grain_cut_direction: String,
    /// Imported grain: 3x3 smoothing passes over the height map.
    #[serde(default)]
    pub grain_smooth: usize,
    /// Imported grain: inclination about the across-cut axis (deg); positive raises the
    /// trailing part (a clearance behind the tip), negative the leading part.
    #[serde(default)]
    pub grain_tilt_deg: f64,
}

impl Tool {
    /// The edge radius after `cut_length_before` metres of cutting (m): the new edge plus the
    /// wear (docs/physics.md, tool wear). Without wear it is `edge_radius` exactly.
    pub fn worn_edge_radius(&self, cut_length_before: f64) -> f64 {
        if self.edge_radius_wear == 0.0 {
            return self.edge_radius;
        }
        self.edge_radius + self.edge_radius_wear * cut_length_before
    }
}

fn default_grain_crop() -> f64 {
    3e-6
}
fn default_grain_triangles() -> usize {
    20_000
}
fn default_grain_direction() -> String {
    "y".into()
}

fn default_clearance() -> f64 {
    7.0
}
fn default_flank() -> f64 {
    60.0
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Kinematics {
    /// Cutting speed (m/s); the tool moves along -x.
    #[serde(default)]
    pub cutting_speed: f64,
    /// Depth of cut below the top of the workpiece (m).
    #[serde(default)]
    pub depth_of_cut: f64,
    /// Gap between the tool and the workpiece's +x face at t = 0 (m); default one spacing.
    #[serde(default)]
    pub start_gap: Option<f64>,
    /// Distance the tool travels (m); with `end_time` unset sets the run length.
    #[serde(default)]
    pub travel: Option<f64>,
    /// Simulated end time (s).
    #[serde(default)]
    pub end_time: Option<f64>,
    /// Cut length the tool has cut before this cut (m): with `tool.edge_radius_wear` it sets
    /// the worn edge radius of a cut in a sequence.
    #[serde(default)]
    pub cut_length_before: f64,
}

impl Default for Kinematics {
    fn default() -> Self {
        Self {
            cutting_speed: 0.0,
            depth_of_cut: 0.0,
            start_gap: None,
            travel: None,
            end_time: None,
            cut_length_before: 0.0,
        }
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Contact {
    /// Coulomb friction coefficient (-).
    #[serde(default)]
    pub friction: f64,
    /// Penalty factor (-): fraction of the penetration removed per step.
    #[serde(default = "default_penalty")]
    pub penalty: f64,
    /// Contact surface offset from particle centres, as a fraction of the spacing (-).
    #[serde(default = "half")]
    pub offset: f64,
    /// Speed-dependent friction: the coefficient at zero sliding speed exceeds `friction` by
    /// this much, decaying as exp(−v_t / friction_decay_speed) (-). 0: Coulomb friction.
    #[serde(default)]
    pub friction_speed_drop: f64,
    /// The sliding speed over which the extra friction decays by 1/e (m/s).
    #[serde(default = "one_m_s")]
    pub friction_decay_speed: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            friction: 0.0,
            penalty: default_penalty(),
            offset: half(),
            friction_speed_drop: 0.0,
            friction_decay_speed: one_m_s(),
        }
    }
}

impl Contact {
    /// The friction coefficient at sliding speed `v_t` (m/s):
    /// μ(v_t) = friction + friction_speed_drop · exp(−v_t / friction_decay_speed)
    /// (docs/physics.md, friction). With no speed drop it is `friction` exactly.
    pub fn friction_at(&self, v_t: f64) -> f64 {
        if self.friction_speed_drop == 0.0 {
            return self.friction;
        }
        self.friction + self.friction_speed_drop * (-v_t / self.friction_decay_speed).exp()
    }
}

fn one_m_s() -> f64 {
    1.0
}
fn default_penalty() -> f64 {
    0.3
}
fn half() -> f64 {
    0.5
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Conduction {
    #[default]
    None,
    Brookshaw,
    Pse,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Thermal {
    /// Master switch for temperature evolution.
    #[serde(default)]
    pub enabled: bool,
    #[serde(default)]
    pub conduction: Conduction,
    /// Taylor-Quinney coefficient: fraction of plastic work turned into heat (-).
    #[serde(default = "default_tq")]
    pub taylor_quinney: f64,
    /// Fraction of friction work that heats the workpiece (-).
    #[serde(default)]
    pub friction_heat_fraction: f64,
}

impl Default for Thermal {
    fn default() -> Self {
        Self {
            enabled: false,
            conduction: Conduction::None,
            taylor_quinney: default_tq(),
            friction_heat_fraction: 0.0,
        }
    }
}
fn default_tq() -> f64 {
    0.9
}

#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KernelKind {
    #[default]
    CubicSpline,
    Wendland,
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    #[serde(default)]
    pub kernel: KernelKind,
    /// Smoothing length over particle spacing (-).
    #[serde(default = "default_h")]
    pub h_over_dx: f64,
    /// Randles-Libersky corrected gradients for the velocity gradient.
    #[serde(default = "yes")]
    pub correction: bool,
    /// Monaghan artificial viscosity alpha (linear) and beta (quadratic).
    #[serde(default = "default_av_alpha")]
    pub av_alpha: f64,
    #[serde(default = "default_av_beta")]
    pub av_beta: f64,
    /// Gray-Monaghan artificial stress factor epsilon (0 disables).
    #[serde(default = "default_as")]
    pub artificial_stress: f64,
    #[serde(default = "default_as_n")]
    pub artificial_stress_exponent: f64,
    /// XSPH factor (0 disables).
    #[serde(default = "default_xsph")]
    pub xsph: f64,
    /// CFL factor (-).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Density multiplier for mass scaling (>= 1).
    #[serde(default = "one")]
    pub mass_scaling: f64,
    /// Time scaling: the tool moves `time_scaling` times faster than `cutting_speed`
    /// while rate laws see strain rates divided by it (>= 1).
    #[serde(default = "one")]
    pub time_scaling: f64,
    /// Mechanics on (off: a pure heat-conduction run on fixed particles).
    #[serde(default = "yes")]
    pub mechanics: bool,
    /// Hard limit on the number of steps.
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// Re-sort particles by cell every this many steps.
    #[serde(default = "default_resort")]
    pub resort_every: u64,
    /// Worker threads (0: all cores).
    #[serde(default)]
    pub threads: usize,
}

fn yes() -> bool {
    true
}
fn default_h() -> f64 {
    1.3
}
fn default_av_alpha() -> f64 {
    1.0
}
fn default_av_beta() -> f64 {
    1.0
}
fn default_as() -> f64 {
    0.3
}
fn default_as_n() -> f64 {
    4.0
}
fn default_xsph() -> f64 {
    0.5
}
fn default_cfl() -> f64 {
    0.3
}
fn default_max_steps() -> u64 {
    10_000_000
}
fn default_resort() -> u64 {
    25
}

impl Default for Solver {
    fn default() -> Self {
        toml::from_str("").expect("solver defaults")
    }
}

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Output directory; relative paths are relative to the working directory.
    #[serde(default)]
    pub dir: Option<String>,
    /// Write a CSV row every this many steps.
    #[serde(default = "one_u")]
    pub csv_every: u64,
    /// Number of field snapshots over the run (VTK and snapshot store).
    #[serde(default = "default_snapshots")]
    pub snapshots: u64,
    #[serde(default = "yes")]
    pub vtk: bool,
    #[serde(default = "yes")]
    pub store: bool,
    /// Fraction of the run, from the end, averaged for steady-state forces (-).
    #[serde(default = "half")]
    pub steady_fraction: f64,
}

fn one_u() -> u64 {
    1
}
fn default_snapshots() -> u64 {
    20
}

impl Default for Output {
    fn default() -> Self {
        toml::from_str("").expect("output defaults")
    }
}
