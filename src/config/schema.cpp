// The case schema: every key with its type, unit, default, documentation and the scenes that use
// it, bound to its field of CaseConfig. Parsing, the resolved case and `ngf describe` all read it.
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "schema.hpp"

namespace ngf::config_detail {

const Names<SceneKind>& scene_names() {
  static const Names<SceneKind> n{{SceneKind::planar_shear, "planar_shear"},
                                  {SceneKind::annular, "annular"},
                                  {SceneKind::chute, "chute"},
                                  {SceneKind::split_bottom, "split_bottom"}};
  return n;
}
const Names<Mode>& mode_names() {
  static const Names<Mode> n{
      {Mode::steady, "steady"}, {Mode::transient, "transient"}, {Mode::transient_to_steady, "transient-to-steady"}};
  return n;
}
const Names<Form>& form_names() {
  static const Names<Form> n{{Form::dynamic, "dynamic"}, {Form::reduced, "reduced"}};
  return n;
}
const Names<DriveKind>& drive_names() {
  static const Names<DriveKind> n{{DriveKind::speed, "speed"}, {DriveKind::stress, "stress"}, {DriveKind::torque, "torque"}};
  return n;
}
const Names<InitialKind>& initial_names() {
  static const Names<InitialKind> n{
      {InitialKind::automatic, "auto"}, {InitialKind::estimate, "estimate"}, {InitialKind::uniform, "uniform"},
      {InitialKind::file, "file"}};
  return n;
}
const Names<SteadyMethod>& steady_method_names() {
  static const Names<SteadyMethod> n{
      {SteadyMethod::automatic, "auto"}, {SteadyMethod::newton, "newton"}, {SteadyMethod::ptc, "ptc"}};
  return n;
}
const Names<ReducedStart>& reduced_start_names() {
  static const Names<ReducedStart> n{{ReducedStart::dynamic, "dynamic"}, {ReducedStart::estimate, "estimate"}};
  return n;
}
const Names<SplitProfile>& split_profile_names() {
  static const Names<SplitProfile> n{{SplitProfile::linear, "linear"}, {SplitProfile::smooth, "smooth"}};
  return n;
}
const Names<PressureFloor>& pressure_floor_names() {
  static const Names<PressureFloor> n{{PressureFloor::inertial, "inertial"}, {PressureFloor::full, "full"}};
  return n;
}
const Names<FluidityBCKind>& fluidity_bc_names() {
  static const Names<FluidityBCKind> n{{FluidityBCKind::zero_flux, "zero_flux"}, {FluidityBCKind::value, "value"}};
  return n;
}
const Names<Cluster>& cluster_names() {
  static const Names<Cluster> n{
      {Cluster::none, "none"}, {Cluster::low, "low"}, {Cluster::high, "high"}, {Cluster::both, "both"}};
  return n;
}

namespace {

const double nan_ = std::numeric_limits<double>::quiet_NaN();
using V = std::vector<std::string>;

// FIELD(solver.rtol): the field as a reference, const or not, from one generic lambda.
#define FIELD(member) [](auto& c) -> auto& { return c.member; }

template <class F>
Binding number(F ref) {
  return {[ref](CaseConfig& c, const Value& v) { ref(c) = std::get<double>(v); },
          [ref](const CaseConfig& c) { return Value(ref(c)); }};
}

// A number or "auto": "auto" leaves the field for resolve_auto (the key is then in auto_keys).
template <class F>
Binding number_or_auto(F ref) {
  return {[ref](CaseConfig& c, const Value& v) {
            if (const double* d = std::get_if<double>(&v)) ref(c) = *d;
          },
          [ref](const CaseConfig& c) { return Value(ref(c)); }};
}

template <class F>
Binding integer(F ref) {
  return {[ref](CaseConfig& c, const Value& v) {
            using T = std::remove_reference_t<decltype(ref(c))>;
            const long x = std::get<long>(v);
            if (x < std::numeric_limits<T>::min() || x > std::numeric_limits<T>::max())
              throw std::out_of_range(fmt::format("the key holds integers from {} to {}", std::numeric_limits<T>::min(),
                                                  std::numeric_limits<T>::max()));
            ref(c) = static_cast<T>(x);
          },
          [ref](const CaseConfig& c) { return Value(static_cast<long>(ref(c))); }};
}

template <class F>
Binding boolean(F ref) {
  return {[ref](CaseConfig& c, const Value& v) { ref(c) = std::get<bool>(v); },
          [ref](const CaseConfig& c) { return Value(ref(c)); }};
}

template <class F>
Binding text(F ref) {
  return {[ref](CaseConfig& c, const Value& v) { ref(c) = std::get<std::string>(v); },
          [ref](const CaseConfig& c) { return Value(ref(c)); }};
}

template <class F>
Binding list(F ref) {
  return {[ref](CaseConfig& c, const Value& v) { ref(c) = std::get<std::vector<double>>(v); },
          [ref](const CaseConfig& c) { return Value(ref(c)); }};
}

// A string with choices stored as its enum; `names` gives the spellings.
template <class E, class F>
Binding choice(F ref, const Names<E>& names) {
  return {[ref, &names](CaseConfig& c, const Value& v) {
            const std::string& s = std::get<std::string>(v);
            for (const auto& [e, n] : names)
              if (n == s) {
                ref(c) = e;
                return;
              }
            throw std::logic_error("choice not in the enum table: " + s);  // convert checked the choices
          },
          [ref, &names](const CaseConfig& c) { return Value(name_of(names, ref(c))); }};
}

// case.name: "" means "the default" (file stem, or default_<scene>), so it never clears a name.
Binding case_name() {
  return {[](CaseConfig& c, const Value& v) {
            if (!std::get<std::string>(v).empty()) c.name = std::get<std::string>(v);
          },
          [](const CaseConfig& c) { return Value(c.name); }};
}

// initial.g: "auto" is std::nullopt, resolved by the scene from its nominal fluidity.
Binding initial_g() {
  return {[](CaseConfig& c, const Value& v) {
            if (const double* d = std::get_if<double>(&v)) c.initial.g = *d;
            else c.initial.g.reset();
          },
          [](const CaseConfig& c) { return c.initial.g ? Value(*c.initial.g) : Value(std::string("auto")); }};
}

// The table: keys, types, defaults, units and docs exactly as the case files have always had them.
std::vector<Entry> make_schema() {
  const V planar{"planar_shear"}, annular{"annular"}, chute{"chute"}, sbsc{"split_bottom"};
  const V one_d{"planar_shear", "annular", "chute"};
  const std::string autov = "auto";
  return {
      {"case.name", Type::string, std::string(""), "", "name of the case; default: the file name without .toml", {}, {}, {}, case_name()},
      {"case.scene", Type::string, std::string(""), "", "scene to simulate (required)", {}, V{"planar_shear", "annular", "chute", "split_bottom"}, {},
       choice(FIELD(scene), scene_names())},
      {"case.mode", Type::string, std::string("steady"), "",
       "steady: direct KINSOL solve; transient: IDA to solver.t_end; transient-to-steady: IDA until the "
       "steady-state detector fires, then a KINSOL polish", {}, {"steady", "transient", "transient-to-steady"}, {},
       choice(FIELD(mode), mode_names())},
      {"case.form", Type::string, std::string("dynamic"), "",
       "dynamic: dg/dt = 0 of the Ginzburg-Landau equation; reduced: the linearised xi(mu) form (steady only)",
       {}, {"dynamic", "reduced"}, {}, choice(FIELD(form), form_names())},

      {"material.preset", Type::string, std::string("hydrogel"), "",
       "parameter set filling the material keys not given: hydrogel (the paper's suspension) or glass_beads",
       {}, {"hydrogel", "glass_beads"}, {}, text(FIELD(material_preset))},
      {"material.mu_s", Type::number_or_auto, autov, "", "static yield stress ratio (preset: hydrogel 0.1)", {}, {}, {},
       number_or_auto(FIELD(material.mu_s))},
      {"material.A", Type::number_or_auto, autov, "", "non-local amplitude (hydrogel 0.4)", {}, {}, {}, number_or_auto(FIELD(material.A))},
      {"material.b", Type::number_or_auto, autov, "", "local rheology coefficient in mu = mu_s + b I^alpha (hydrogel 0.52)", {}, {}, {},
       number_or_auto(FIELD(material.b))},
      {"material.alpha", Type::number_or_auto, autov, "", "local rheology exponent (hydrogel 0.37)", {}, {}, {},
       number_or_auto(FIELD(material.alpha))},
      {"material.d", Type::number_or_auto, autov, "m", "particle diameter (hydrogel 2.4e-3)", {}, {}, {}, number_or_auto(FIELD(material.d))},
      {"material.rho", Type::number_or_auto, autov, "kg/m^3", "particle material density, enters I (hydrogel 999)", {}, {}, {},
       number_or_auto(FIELD(material.rho))},
      {"material.drho", Type::number_or_auto, autov, "kg/m^3", "particle minus fluid density, enters the weight (hydrogel 2)", {}, {}, {},
       number_or_auto(FIELD(material.drho))},
      {"material.phi", Type::number_or_auto, autov, "", "solid fraction (hydrogel 0.64)", {}, {}, {}, number_or_auto(FIELD(material.phi))},
      {"material.t0", Type::number, 1.0, "s", "fluidity time scale; sets transient times only", {}, {}, {}, number(FIELD(material.t0))},

      {"gravity.G", Type::number, 9.81, "m/s^2", "gravitational acceleration", {"planar_shear", "chute", "split_bottom"}, {}, {},
       number(FIELD(G))},

      {"geometry.L", Type::number, 0.048, "m", "gap between the fixed wall (y = 0) and the driving wall (y = L)", planar, {}, {},
       number(FIELD(geometry.L))},
      {"geometry.R_i", Type::number, 0.02, "m", "inner (driving) cylinder radius", annular, {}, {}, number(FIELD(geometry.R_i))},
      {"geometry.R_o", Type::number, 0.06, "m", "outer (fixed) cylinder radius", annular, {}, {}, number(FIELD(geometry.R_o))},
      {"geometry.H", Type::number, 0.048, "m", "layer thickness normal to the base (chute); fill height (split_bottom)",
       {"chute", "split_bottom"}, {}, {{"split_bottom", 0.05}}, number(FIELD(geometry.H))},
      {"geometry.R_S", Type::number, 0.0475, "m", "split radius: the bottom disk r < R_S rotates, the ring beyond is still", sbsc, {}, {},
       number(FIELD(geometry.R_S))},
      {"geometry.R_shaft", Type::number, 0.005, "m",
       "radius of the central shaft, rotating with the disk (an assumption: the paper does not give it)", sbsc, {}, {},
       number(FIELD(geometry.R_shaft))},
      {"geometry.R_out", Type::number, 0.07, "m", "radius of the still outer wall (an assumption: the paper does not give it)", sbsc, {}, {},
       number(FIELD(geometry.R_out))},
      {"geometry.split_width", Type::number_or_auto, autov, "m",
       "the bottom speed falls linearly from omega0 to 0 over [R_S - w/2, R_S + w/2]; auto: one particle diameter d; "
       "0: the sharp split (stress singular there: velocities converge with the grid, the torque does not)", sbsc, {}, {},
       number_or_auto(FIELD(geometry.split_width))},
      {"geometry.split_profile", Type::string, std::string("linear"), "",
       "shape of the fall of the bottom speed over the split: linear (docs/model.md) or smooth (3s^2 - 2s^3, C1: "
       "no kinks, so the wall stress stays bounded; the torque's error goes as h^2 ln h + h^2, the expansion "
       "torque_extrapolation uses)", sbsc,
       {"linear", "smooth"}, {}, choice(FIELD(geometry.split_profile), split_profile_names())},
      {"drive.omega0", Type::number, 0.02, "rad/s", "angular speed of the disk and shaft", sbsc, {}, {}, number(FIELD(drive.omega0))},
      {"geometry.theta_deg", Type::number, 11.0, "deg", "inclination of the base", chute, {}, {}, number(FIELD(geometry.theta_deg))},

      {"drive.kind", Type::string, std::string("speed"), "",
       "planar_shear: speed | stress (top wall); annular: speed | torque (inner wall)",
       {"planar_shear", "annular"}, {"speed", "stress", "torque"}, {}, choice(FIELD(drive.kind), drive_names())},
      {"drive.wall_speed", Type::number, 1e-3, "m/s", "speed of the top wall (drive.kind = speed)", planar, {}, {},
       number(FIELD(drive.wall_speed))},
      {"drive.wall_stress", Type::number, nan_, "Pa", "shear stress applied by the top wall (drive.kind = stress)", planar, {}, {},
       number(FIELD(drive.wall_stress))},
      {"drive.inner_speed", Type::number, 0.01, "rad/s", "angular speed of the inner wall (drive.kind = speed)", annular, {}, {},
       number(FIELD(drive.inner_speed))},
      {"drive.inner_torque", Type::number, nan_, "N m/m",
       "torque per unit height applied by the inner wall (drive.kind = torque)", annular, {}, {}, number(FIELD(drive.inner_torque))},

      {"pressure.P_top", Type::number, 100.0, "Pa",
       "confining pressure at the top (planar, chute), uniform (annular), of the top plate (split_bottom; 0: free surface)", {}, {},
       {{"chute", 0.0}, {"split_bottom", 0.0}}, number(FIELD(pressure.P_top))},
      {"pressure.gravity", Type::boolean, false, "", "add the weight of the layer to P (planar_shear; depth measured from the top wall)",
       planar, {}, {}, boolean(FIELD(pressure.gravity))},
      {"pressure.P_min", Type::number_or_auto, autov, "Pa",
       "pressure floor, max(P, P_min), where pressure.floor says. auto: weight of half a particle layer, "
       "phi drho G_n d / 2 (0 without gravity)", {}, {}, {},
       number_or_auto(FIELD(pressure.P_min))},
      {"pressure.floor", Type::string, std::string("inertial"), "",
       "where P_min floors the pressure: inertial = in the inertial number I (and so g_loc) only, the viscosity P/g "
       "and the stress ratio tau/P use the unfloored P; full = in P/g, tau/P and I (docs/model.md section 3)", {},
       {"inertial", "full"}, {}, choice(FIELD(pressure.floor), pressure_floor_names())},

      {"fluidity.bc_lo", Type::string, std::string("zero_flux"), "",  // 1D scenes only
       "fluidity condition at the low end (y = 0 or r = R_i): zero_flux | value", one_d, {"zero_flux", "value"},
       {{"chute", std::string("value")}}, choice(FIELD(fluidity.bc_lo), fluidity_bc_names())},
      {"fluidity.bc_hi", Type::string, std::string("zero_flux"), "", "fluidity condition at the high end: zero_flux | value", one_d,
       {"zero_flux", "value"}, {}, choice(FIELD(fluidity.bc_hi), fluidity_bc_names())},
      {"fluidity.g_lo", Type::number, 0.0, "1/s", "g at the low end when bc_lo = value (chute: 0, a rough base)", one_d, {}, {},
       number(FIELD(fluidity.g_lo))},
      {"fluidity.g_hi", Type::number, 0.0, "1/s", "g at the high end when bc_hi = value", one_d, {}, {}, number(FIELD(fluidity.g_hi))},

      {"grid.n", Type::integer, 400L, "", "number of cells (at least 3)", one_d, {}, {}, integer(FIELD(grid.n))},
      {"grid.nr", Type::integer, 120L, "", "cells along r", sbsc, {}, {}, integer(FIELD(grid.nr))},
      {"grid.nz", Type::integer, 60L, "", "cells along z", sbsc, {}, {}, integer(FIELD(grid.nz))},
      {"grid.r_beta", Type::number, 3.0, "", "sinh clustering of the r cells about the split radius R_S (0 = uniform)", sbsc, {}, {},
       number(FIELD(grid.r_beta))},
      {"grid.z_beta", Type::number, 1.5, "", "tanh clustering of the z cells towards the bottom (0 = uniform)", sbsc, {}, {},
       number(FIELD(grid.z_beta))},
      {"grid.r_wall_beta", Type::number, 0.0, "",
       "additional tanh clustering of the r cells towards the shaft and the outer wall (0 = none)", sbsc, {}, {},
       number(FIELD(grid.r_wall_beta))},
      {"grid.cluster", Type::string, std::string("none"), "", "where stretching puts small cells: none | low | high | both", one_d,
       {"none", "low", "high", "both"}, {}, choice(FIELD(grid.cluster), cluster_names())},
      {"grid.beta", Type::number, 0.0, "",
       "tanh stretching strength (0 = uniform, up to 20; the largest cell may be at most 1e6 times the smallest)", one_d, {}, {},
       number(FIELD(grid.beta))},

      {"initial.kind", Type::string, std::string("auto"), "",
       "initial state (the start of a transient, the first guess of a steady solve): estimate = local-rheology "
       "estimate with a floor; uniform = g = initial.g everywhere; auto = estimate for steady, uniform for transients; "
       "file = the state of an earlier result (initial.file), carried to this grid if it has another",
       {}, {"auto", "estimate", "uniform", "file"}, {}, choice(FIELD(initial.kind), initial_names())},
      {"initial.g", Type::number_or_auto, autov, "1/s",
       "uniform initial fluidity; auto: 1e-3 times the nominal fluidity of the drive", {}, {}, {}, initial_g()},
      {"initial.file", Type::string, std::string(""), "",
       "initial.kind = file: the HDF5 result or checkpoint (<dir>.checkpoint.h5) to start from; a relative path is taken "
       "from the working directory", {}, {}, {}, text(FIELD(initial.file))},
      {"initial.snapshot", Type::integer, -1L, "",
       "initial.kind = file: which state of the file: -1 = the final fields, k >= 0 = snapshot k of /series", {}, {}, {},
       integer(FIELD(initial.snapshot))},
      {"initial.time", Type::number, nan_, "s",
       "initial.kind = file: the snapshot nearest to this time instead of initial.snapshot (nan: by initial.snapshot)", {},
       {}, {}, number(FIELD(initial.time))},
      {"initial.resume", Type::boolean, false, "",
       "initial.kind = file: continue at the time of that state (a restart of a transient, its schedule included) "
       "instead of starting at t = 0", {}, {}, {}, boolean(FIELD(initial.resume))},

      {"solver.rtol", Type::number, 1e-6, "",
       "IDA error tolerance: relative on g (absolute on ln g) and on w relative to the wall speed (transient-to-steady "
       "with solver.polish and no schedule: on g relative to the nominal fluidity where g is below it, at most 0.1 on "
       "ln g)", {}, {}, {},
       number(FIELD(solver.rtol))},
      {"solver.atol", Type::number, 1e-8, "", "added to solver.rtol in the same scaling", {}, {}, {}, number(FIELD(solver.atol))},
      {"solver.ftol", Type::number, 1e-10, "",
       "steady residual max-norm target (momentum in units of w_wall, fluidity as a relative rate)", {}, {}, {},
       number(FIELD(solver.ftol))},
      {"solver.max_iters", Type::integer, 100L, "", "Newton iterations per KINSOL solve", {}, {}, {}, integer(FIELD(solver.max_iters))},
      {"solver.t_end", Type::number_or_auto, autov, "s", "end time of a transient (auto: 1e4 t0)", {}, {}, {},
       number_or_auto(FIELD(solver.t_end))},
      {"solver.n_out", Type::integer, 40L, "", "number of log-spaced output times when solver.output_times is empty", {}, {}, {},
       integer(FIELD(solver.n_out))},
      {"solver.output_times", Type::list, std::vector<double>{}, "s", "output times of a transient", {}, {}, {},
       list(FIELD(solver.output_times))},
      {"solver.max_steps", Type::integer, 100000L, "", "cap on IDA steps", {}, {}, {}, integer(FIELD(solver.max_steps))},
      {"solver.ss_tol", Type::number, 1e-6, "",
       "steady-state detector: max over cells of |t0 dg/dt| / g below this ends a transient-to-steady run", {}, {}, {},
       number(FIELD(solver.ss_tol))},
      {"solver.polish", Type::boolean, true, "",
       "polish the detected steady state with KINSOL (without it the end state of IDA is accepted if its residual is within "
       "2 ss_tol + rtol + atol: keep rtol at ss_tol / 10 or below)", {}, {}, {}, boolean(FIELD(solver.polish))},
      {"solver.handover", Type::number, 1.0, "",
       "transient-to-steady with solver.polish: KINSOL is tried from the IDA state of the last stage once the steady "
       "measure (as for solver.ss_tol) falls below this, again each time it falls by another factor sqrt(10) after a "
       "failed try; the first try that converges ends the run (the series end there); 0 (or at most ss_tol): only at "
       "the detector", {}, {}, {}, number(FIELD(solver.handover))},
      {"solver.reduced_start", Type::string, std::string("dynamic"), "",
       "first guess of a reduced-form solve: dynamic = the dynamic steady state (the forms differ at second "
       "order), estimate = the local-rheology estimate", {}, {"dynamic", "estimate"}, {},
       choice(FIELD(solver.reduced_start), reduced_start_names())},
      {"solver.steady_method", Type::string, std::string("auto"), "",
       "steady solver: auto = exact Newton, pseudo-transient continuation if Newton fails, and both again from the "
       "scene's estimate if a uniform first guess (initial.kind = uniform) fails; newton = Newton only; "
       "ptc = pseudo-transient continuation from the first guess, then Newton", {}, {"auto", "newton", "ptc"}, {},
       choice(FIELD(solver.steady_method), steady_method_names())},
      {"solver.sequencing", Type::boolean, true, "",
       "steady solves on more than 100 cells start from the solution on a 4 times coarser grid (recursively)", {}, {}, {},
       boolean(FIELD(solver.sequencing))},
      {"solver.mu_eps", Type::number, 1e-9, "", "stress-ratio regularisation: mu = sqrt((gdot/g)^2 + mu_eps^2)", {}, {}, {},
       number(FIELD(solver.mu_eps))},
      {"solver.arrest_ratio", Type::number, 1e-12, "",
       "a state whose max g is below this times the nominal fluidity counts as arrested (g -> 0)", {}, {}, {},
       number(FIELD(solver.arrest_ratio))},

      {"output.dir", Type::string, std::string(""), "", "output directory; default out/<case name> (--out overrides)", {}, {}, {},
       text(FIELD(output.dir))},
      {"output.probes", Type::list, std::vector<double>{}, "m",
       "1D: positions (y or r) where w/w_wall, g, mu are reported, default the quarter points; split_bottom: "
       "pairs (r/R_S, z/H) flattened, default [0.5, 0.5, 0.8, 0.5, 0.8, 0.9, 1.0, 0.5] (then dimensionless)", {}, {}, {},
       list(FIELD(output.probes))},
      // output.fields (reserved) is not exposed
      {"output.local_solution", Type::boolean, false, "", "also write the local (A = 0) solution of the scene", {}, {}, {},
       boolean(FIELD(output.local_solution))},
      {"output.snapshots", Type::boolean, true, "", "write field snapshots of transient runs at the output times", {}, {}, {},
       boolean(FIELD(output.snapshots))},
      {"output.checkpoint_s", Type::number, 0.0, "s",
       "a transient writes its state to <output dir>.checkpoint.h5 every this many seconds of wall time (0: never); "
       "initial.kind = file with initial.resume = true continues from it", {}, {}, {}, number(FIELD(output.checkpoint_s))},
      {"output.checkpoint_steps", Type::integer, 0L, "",
       "... and every this many IDA steps (0: never)", {}, {}, {}, integer(FIELD(output.checkpoint_steps))},
      {"check.max_dw_forms", Type::number, nan_, "",
       "ngf check: a bound on max |w_dynamic - w_reduced| / w_wall, asserted when set (physics: the forms differ at "
       "second order, so it is no numerical error; nan: reported, not asserted)", {}, {}, {},
       number(FIELD(check.max_dw_forms))},
      {"check.max_dg_forms", Type::number, nan_, "",
       "ngf check: a bound on max |g_dynamic - g_reduced| / max g, asserted when set (nan: reported, not asserted)", {}, {},
       {}, number(FIELD(check.max_dg_forms))},
      {"check.stability", Type::boolean, true, "", "ngf check: restart IDA from the perturbed steady state", {}, {}, {},
       boolean(FIELD(check.stability))},
      {"check.perturbation", Type::number, 1e-3, "", "ngf check: relative perturbation of g for the stability check", {}, {}, {},
       number(FIELD(check.perturbation))},
      {"series.key", Type::string, std::string(""), "",
       "a case key to sweep (e.g. geometry.H or pressure.P_top); empty: a single run", {}, {}, {}, text(FIELD(series.key))},
      {"series.values", Type::list, std::vector<double>{}, "",
       "values of series.key, one run each (in parallel on the available cores), in the key's unit", {}, {}, {},
       list(FIELD(series.values))},
      {"onset.parameter", Type::string, std::string(""), "",
       "ngf onset: the case key whose critical value is found by root finding on the leading growth rate of g = 0 "
       "(any numeric key, e.g. material.mu_s or pressure.P_top); empty: the scene's load (chute geometry.H, "
       "planar shear drive.wall_stress, annulus drive.inner_torque)", {}, {}, {}, text(FIELD(onset.parameter))},
      {"onset.bracket", Type::list, std::vector<double>{}, "",
       "ngf onset: [lo, hi], values of onset.parameter on either side of the onset; empty: searched from the case's "
       "value by factors of 2", {}, {}, {}, list(FIELD(onset.bracket))},
      {"onset.rtol", Type::number, 1e-10, "", "ngf onset: relative tolerance of the critical value", {}, {}, {},
       number(FIELD(onset.rtol))},
      {"limits.max_cells", Type::integer, 1000000L, "",
       "largest grid a case may ask for: grid.n (1D) or grid.nr x grid.nz (split_bottom, about 5 kB of memory per cell); "
       "raise it on purpose, up to 1e8", {}, {}, {}, integer(FIELD(limits.max_cells))},
      {"limits.max_outputs", Type::integer, 10000L, "",
       "largest number of output times of a transient (solver.n_out, the length of solver.output_times)", {}, {}, {},
       integer(FIELD(limits.max_outputs))},
      {"limits.max_output_mb", Type::number, 500.0, "MB",
       "largest estimated time series of a transient, held in memory and written to the HDF5 file: output times x "
       "(w and g per cell with output.snapshots, and the scalars) x 8 bytes", {}, {}, {}, number(FIELD(limits.max_output_mb))},
      {"limits.max_series", Type::integer, 1000L, "", "largest number of members of a series (series.values)", {}, {}, {},
       integer(FIELD(limits.max_series))},
  };
}

#undef FIELD

// The choices of an enum key must be the spellings of its enum: a mismatch is a programming error.
void check_choices(const std::vector<Entry>& s) {
  CaseConfig probe;
  for (const Entry& e : s) {
    if (e.choices.empty() || e.key == "material.preset") continue;  // the preset stays a string
    for (const std::string& ch : e.choices) {
      e.bind.set(probe, ch);  // throws logic_error for a spelling the enum lacks
      if (std::get<std::string>(e.bind.get(probe)) != ch)
        throw std::logic_error("schema: " + e.key + " spells " + ch + " back differently");
    }
  }
}

}  // namespace

const std::vector<Entry>& schema() {
  static const std::vector<Entry> s = [] {
    std::vector<Entry> t = make_schema();
    check_choices(t);
    return t;
  }();
  return s;
}

const Entry* find_entry(const std::string& key) {
  for (const Entry& e : schema())
    if (e.key == key) return &e;
  return nullptr;
}

bool applies(const Entry& e, SceneKind s) {
  return e.scenes.empty() || std::find(e.scenes.begin(), e.scenes.end(), name_of(scene_names(), s)) != e.scenes.end();
}

const Value& default_for(const Entry& e, SceneKind s) {
  auto it = e.scene_defaults.find(name_of(scene_names(), s));
  return it != e.scene_defaults.end() ? it->second : e.def;
}

bool is_numeric(Type t) { return t == Type::number || t == Type::integer || t == Type::number_or_auto; }

namespace {
// TOML basic string: quotes, backslashes and control characters escaped (a name or directory
// with a quote must still load back).
std::string quote(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') out += '\\', out += ch;
    else if (u < 0x20 || u == 0x7f) out += fmt::format("\\u{:04X}", u);
    else out += ch;
  }
  return out + "\"";
}
std::string number_text(double d) { return std::isnan(d) ? "nan" : fmt::format("{}", d); }
}  // namespace

std::string format_value(const Value& v) {
  struct Visitor {
    std::string operator()(double d) const { return number_text(d); }
    std::string operator()(long l) const { return std::to_string(l); }
    std::string operator()(bool b) const { return b ? "true" : "false"; }
    std::string operator()(const std::string& s) const { return quote(s); }
    std::string operator()(const std::vector<double>& l) const {
      std::vector<std::string> p;
      for (double d : l) p.push_back(number_text(d));
      return fmt::format("[{}]", fmt::join(p, ", "));
    }
  };
  return std::visit(Visitor{}, v);
}

}  // namespace ngf::config_detail
