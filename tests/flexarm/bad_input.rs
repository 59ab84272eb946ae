//! Every kind of bad input gives one located message: file, line, column,
//! key, allowed range or expectation, value found. Exact texts.

use std::path::Path;

use flexarm::problem::Problem;

const LINK: &str = "[[links]]\nlength_m = 1.0\nelements = 4\nyoungs_modulus_pa = 69.0e9\ndensity_kg_m3 = 2766.7\ndiameter_m = 0.01\n";

/// The first line of the error for `text` read as `bad.toml`.
fn error(text: &str) -> String {
    let e = Problem::parse(Path::new("bad.toml"), text).expect_err("must be rejected");
    e.to_string().lines().next().unwrap().to_string()
}

fn with(find: &str, replace: &str) -> String {
    assert!(LINK.contains(find));
    LINK.replacen(find, replace, 1)
}

#[test]
fn fixtures_give_their_exact_messages() {
    let two = format!("{LINK}{LINK}");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "unknown key",
            format!("{LINK}colour = \"red\"\n"),
            "bad.toml:7:1: links[1].colour: unknown key `colour`, expected one of `length_m`, `elements`, `youngs_modulus_pa`, `density_kg_m3`, `diameter_m`, `diameters_m`, `taper`, `yield_strength_pa`, `section`",
        ),
        (
            "unknown section",
            format!("{LINK}[wind]\nspeed_m_s = 3.0\n"),
            "bad.toml:7:2: wind: unknown key `wind`, expected one of `name`, `description`, `links`, `hub`, `joints`, `payload`, `modes`, `torques`, `drives`, `pose_rad`, `metrics`, `gravity`, `simulation`, `sweep`, `optimization`, `study`",
        ),
        (
            "wrong type",
            with("elements = 4", "elements = \"four\""),
            "bad.toml:3:12: links[1].elements: invalid type: string \"four\", expected a whole number",
        ),
        (
            "an array of tables for a table",
            format!("{LINK}[[hub]]\nmass_ratio = 5.0\n"),
            "bad.toml:7:1: hub: must be a table, got an array (write [hub], not [[hub]])",
        ),
        (
            "an inline array for a table",
            format!("simulation = [{{ end_time_s = 1.0 }}]\n{LINK}"),
            "bad.toml:1:15: simulation: must be a table, got an array (write [simulation], not [[simulation]])",
        ),
        (
            "a table for an array of tables",
            LINK.replace("[[links]]", "[links]"),
            "bad.toml:1:1: links: must be an array of tables, got a table (write [[links]] for each entry, not [links])",
        ),
        (
            "a table for an array of numbers is serde's message",
            format!("pose_rad = {{ a = 1 }}\n{LINK}"),
            "bad.toml:1:12: pose_rad: invalid type: table, expected an array",
        ),
        (
            "an array entry of the wrong type is still the entry's error",
            format!("pose_rad = [0.1, \"x\"]\n{LINK}"),
            "bad.toml:1:18: pose_rad[2]: invalid type: string \"x\", expected a number",
        ),
        (
            "negative length",
            with("length_m = 1.0", "length_m = -1.0"),
            "bad.toml:2:12: links[1].length_m: must be > 0, got -1",
        ),
        (
            "zero diameter",
            with("diameter_m = 0.01", "diameter_m = 0.0"),
            "bad.toml:6:14: links[1].diameter_m: must be > 0, got 0",
        ),
        (
            "zero density (an integer is a number too)",
            with("density_kg_m3 = 2766.7", "density_kg_m3 = 0"),
            "bad.toml:5:17: links[1].density_kg_m3: must be > 0, got 0",
        ),
        (
            "zero modulus",
            with("youngs_modulus_pa = 69.0e9", "youngs_modulus_pa = 0.0"),
            "bad.toml:4:21: links[1].youngs_modulus_pa: must be > 0, got 0",
        ),
        (
            "zero elements",
            with("elements = 4", "elements = 0"),
            "bad.toml:3:12: links[1].elements: must be in 1..=2000, got 0",
        ),
        (
            "NaN",
            with("length_m = 1.0", "length_m = nan"),
            "bad.toml:2:12: links[1].length_m: must be > 0, got NaN",
        ),
        (
            "infinity",
            with("youngs_modulus_pa = 69.0e9", "youngs_modulus_pa = inf"),
            "bad.toml:4:21: links[1].youngs_modulus_pa: must be > 0, got inf",
        ),
        (
            "wrong number of nodal diameters",
            with("diameter_m = 0.01", "diameters_m = [0.01, 0.01, 0.01]"),
            "bad.toml:6:15: links[1].diameters_m: needs elements + 1 = 5 nodal values, got 3",
        ),
        (
            "bad nodal diameter",
            with(
                "diameter_m = 0.01",
                "diameters_m = [0.01, 0.01, -0.01, 0.01, 0.01]",
            ),
            "bad.toml:6:28: links[1].diameters_m[3]: must be > 0, got -0.01",
        ),
        (
            "two section kinds",
            format!("{LINK}taper = {{ root_m = 0.01, tip_m = 0.005 }}\n"),
            "bad.toml:1:1: links[1]: give exactly one of diameter_m, diameters_m, taper; got more than one",
        ),
        (
            "no section",
            with("diameter_m = 0.01\n", ""),
            "bad.toml:1:1: links[1]: needs its diameter: one of diameter_m, diameters_m or taper",
        ),
        (
            "missing key",
            with("length_m = 1.0\n", ""),
            "bad.toml:1:1: links[1]: missing key `length_m`",
        ),
        (
            "wrong joint count",
            format!("{two}[[joints]]\nmass_kg = 0.1\n[[joints]]\nmass_kg = 0.1\n"),
            "bad.toml:13:1: joints: needs 1 entry (one per joint between 2 links), got 2",
        ),
        (
            "hub ratio without radius",
            format!("{LINK}[hub]\nmass_ratio = 5.0\n"),
            "bad.toml:7:1: hub: mass_ratio needs radius_m (the hub is a solid disc: J = ½ m r²)",
        ),
        (
            "clamped hub with inertia",
            format!("{LINK}[hub]\nclamped = true\ninertia_kg_m2 = 0.1\n"),
            "bad.toml:7:1: hub: a clamped hub takes no inertia_kg_m2, mass_ratio or radius_m",
        ),
        (
            "negative payload",
            format!("{LINK}[payload]\nmass_kg = -0.1\n"),
            "bad.toml:8:11: payload.mass_kg: must be ≥ 0, got -0.1",
        ),
        (
            "payload ratio and mass",
            format!("{LINK}[payload]\nmass_kg = 0.1\nmass_ratio = 0.1\n"),
            "bad.toml:7:1: payload: give either mass_ratio or mass_kg, not both",
        ),
        (
            "mode count",
            format!("{LINK}[modes]\ncount = 0\n"),
            "bad.toml:8:9: modes.count: must be in 1..=8, got 0",
        ),
        (
            "torque count",
            format!("{two}[[torques]]\nprofile = \"sine\"\n"),
            "bad.toml:13:1: torques: needs 2 entries (hub, then each joint), got 1",
        ),
        (
            "unknown profile",
            format!("{LINK}[[torques]]\nprofile = \"square\"\n"),
            "bad.toml:8:11: torques[1].profile: must be one of sine, bang-bang, triangular, trapezoidal, table, none; got \"square\"",
        ),
        (
            "zero duration",
            format!("{LINK}[[torques]]\nprofile = \"sine\"\nduration_s = 0.0\n"),
            "bad.toml:9:14: torques[1].duration_s: must be > 0, got 0",
        ),
        (
            "key of another profile",
            format!("{LINK}[[torques]]\nprofile = \"sine\"\nramp_fraction = 0.2\n"),
            "bad.toml:9:17: torques[1].ramp_fraction: does not apply to profile \"sine\"",
        ),
        (
            "ramp fraction",
            format!("{LINK}[[torques]]\nprofile = \"trapezoidal\"\nramp_fraction = 0.7\n"),
            "bad.toml:9:17: torques[1].ramp_fraction: must be in (0, 0.5], got 0.7",
        ),
        (
            "table not increasing",
            format!(
                "{LINK}[[torques]]\nprofile = \"table\"\ntimes_s = [0.0, 1.0, 1.0]\nvalues_nm = [0.0, 1.0, 0.0]\n"
            ),
            "bad.toml:9:22: torques[1].times_s[3]: must be strictly increasing, got 1 after 1",
        ),
        (
            "table lengths",
            format!("{LINK}[[torques]]\nprofile = \"table\"\ntimes_s = [0.0, 1.0]\nvalues_nm = [0.0]\n"),
            "bad.toml:10:13: torques[1].values_nm: needs as many values as times_s (2, at least 2), got 1",
        ),
        (
            "clamped hub torque",
            format!("{LINK}[hub]\nclamped = true\n[[torques]]\nprofile = \"sine\"\namplitude_nm = 1.0\n"),
            "bad.toml:9:1: torques[1]: a clamped hub has no actuator: profile must be \"none\"",
        ),
        (
            "unstable newmark",
            format!("{LINK}[simulation]\nnewmark = {{ beta = 0.1, gamma = 0.5 }}\n"),
            "bad.toml:8:20: simulation.newmark.beta: must be ≥ γ/2 = 0.25 for unconditional stability (2β ≥ γ ≥ ½), got 0.1",
        ),
        (
            "time step",
            format!("{LINK}[simulation]\nend_time_s = 1.0\ntime_step_s = 2.0\n"),
            "bad.toml:9:15: simulation.time_step_s: must be in [1e-9, 1], got 2",
        ),
        (
            "negative damping",
            format!("{LINK}[simulation]\nrayleigh = {{ alpha = -1.0 }}\n"),
            "bad.toml:8:22: simulation.rayleigh.alpha: must be ≥ 0, got -1",
        ),
        (
            "sweep key unknown",
            format!("{LINK}[sweep]\nparameter = \"payload.mass\"\nvalues = [0.1]\n"),
            "bad.toml:9:11: sweep.values[1]: payload.mass = 0.1 gives an invalid problem: payload.mass: unknown key `mass`, expected one of `mass_ratio`, `mass_kg`, `inertia_kg_m2`",
        ),
        (
            "sweep index out of range",
            format!("{LINK}[sweep]\nparameter = \"links.3.length_m\"\nvalues = [0.1]\n"),
            "bad.toml:8:13: sweep.parameter: links has 1 entries (1-based), got index \"3\"",
        ),
        (
            "sweep value out of range",
            format!("{LINK}[sweep]\nparameter = \"links.1.length_m\"\nvalues = [0.5, -1.0]\n"),
            "bad.toml:9:16: sweep.values[2]: links.1.length_m = -1 gives an invalid problem: links[1].length_m: must be > 0, got -1",
        ),
        (
            "sweep value type",
            format!("{LINK}[sweep]\nparameter = \"links.1.length_m\"\nvalues = [[1.0]]\n"),
            "bad.toml:9:11: sweep.values[1]: must be a number or a string, got array",
        ),
        (
            "sweep no values",
            format!("{LINK}[sweep]\nparameter = \"links.1.length_m\"\nvalues = []\n"),
            "bad.toml:9:10: sweep.values: needs at least one value, got none",
        ),
        (
            "sweep path through a value",
            format!("{LINK}[sweep]\nparameter = \"links.1.length_m.x\"\nvalues = [1]\n"),
            "bad.toml:8:13: sweep.parameter: length_m is a value, not a table or list: cannot set x",
        ),
        (
            "optimization bounds missing",
            format!("{LINK}[optimization]\nlinks = [1]\n"),
            "bad.toml:7:1: optimization: missing key `diameter_min_m`",
        ),
        (
            "optimization link out of range",
            format!("{LINK}[optimization]\nlinks = [2]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\n"),
            "bad.toml:8:10: optimization.links[1]: must be in 1..=1, got 2",
        ),
        (
            "min-mass without its target",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nobjective = \"min-mass\"\n"
            ),
            "bad.toml:7:1: optimization.fundamental_min_hz: objective = \"min-mass\" needs fundamental_min_hz, the frequency to reach",
        ),
        (
            "min-mass with mass targets",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nobjective = \"min-mass\"\nfundamental_min_hz = 25.0\nmass_max_kg = [0.1]\n"
            ),
            "bad.toml:12:15: optimization.mass_max_kg: does not apply to objective = \"min-mass\", which chooses the designed links' masses",
        ),
        (
            "a frequency target without min-mass",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nfundamental_min_hz = 25.0\n"
            ),
            "bad.toml:10:22: optimization.fundamental_min_hz: is the target of objective = \"min-mass\"; add that objective or remove the key",
        ),
        (
            "a deflection limit without gravity",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nstatic_tip_deflection_max_m = 0.001\n"
            ),
            "bad.toml:10:31: optimization.static_tip_deflection_max_m: needs a load: give [gravity] acceleration_m_s2",
        ),
        (
            "unknown objective",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nobjective = \"lightest\"\n"
            ),
            "bad.toml:10:13: optimization.objective: must be \"max-fundamental\" or \"min-mass\", got \"lightest\"",
        ),
        (
            "optimization bounds reversed",
            format!("{LINK}[optimization]\ndiameter_min_m = 0.02\ndiameter_max_m = 0.005\n"),
            "bad.toml:9:18: optimization.diameter_max_m: must be > diameter_min_m = 0.02, got 0.005",
        ),
        (
            "optimization initial mass outside bounds",
            format!("{LINK}[optimization]\ndiameter_min_m = 0.012\ndiameter_max_m = 0.02\n"),
            "bad.toml:7:1: optimization: link 1 keeps its initial mass 0.217296 kg, but the diameter bounds allow only [0.312906, 0.869184] kg",
        ),
        (
            "optimization parametrization",
            format!(
                "{LINK}[optimization]\nparametrization = \"cubic\"\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\n"
            ),
            "bad.toml:8:19: optimization.parametrization: must be \"nodal\", \"linear\" or { bspline = k }, got \"cubic\"",
        ),
        (
            "optimization control points",
            format!(
                "{LINK}[optimization]\nparametrization = {{ bspline = 9 }}\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\n"
            ),
            "bad.toml:8:19: optimization.parametrization.bspline: must be in 2..=5 (control points ≤ nodes), got 9",
        ),
        (
            "optimization move limit",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nmove_limit = 0.0\n"
            ),
            "bad.toml:10:14: optimization.move_limit: must be in (0, 1], got 0",
        ),
        (
            "bad name",
            format!("name = \"../up\"\n{LINK}"),
            "bad.toml:1:8: name: must be letters, digits, '-', '_' or '.', not starting with '.' (a folder name), got \"../up\"",
        ),
        (
            "syntax",
            format!("{LINK}[hub\n"),
            "bad.toml:7:5: (syntax): unclosed table, expected `]`",
        ),
        (
            "number beyond a double",
            LINK.replace("length_m = 1.0", "length_m = 1e400"),
            "bad.toml:2:12: links[1].length_m: is beyond the largest 64-bit float (1.8e308)",
        ),
        (
            "date for a number",
            LINK.replace("length_m = 1.0", "length_m = 1979-05-27"),
            "bad.toml:2:12: links[1].length_m: invalid type: date-time, expected a number",
        ),
        (
            "more modes in the bound than a clamped arm has",
            format!(
                "{LINK}[hub]\nclamped = true\n[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nmodes_in_bound = 9\n"
            ),
            "bad.toml:12:18: optimization.modes_in_bound: must be in 1..=8, got 9",
        ),
        (
            "more modes in the bound than a locked joint leaves",
            format!(
                "{two}[[drives]]\n[[drives]]\nkind = \"locked\"\n[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nmodes_in_bound = 17\n"
            ),
            "bad.toml:19:18: optimization.modes_in_bound: must be in 1..=16, got 17",
        ),
        (
            "joints of one link",
            format!("{LINK}[[joints]]\nmass_ratio = 0.01\n"),
            "bad.toml:7:1: joints: needs none (one link has no joints), got 1",
        ),
        (
            "torques of one link",
            format!("{LINK}[[torques]]\n[[torques]]\n"),
            "bad.toml:7:1: torques: needs 1 entry (hub, then each joint), got 2",
        ),
        (
            "key defined twice",
            format!("{two}elements = 8\n"),
            "bad.toml:13:1: links[2].elements: defined twice (first at line 9, column 1)",
        ),
        (
            "table defined twice",
            format!("[hub]\nmass_ratio = 5.0\n{LINK}[hub]\n"),
            "bad.toml:9:2: hub: defined twice (first at line 1, column 2)",
        ),
        (
            "drive count",
            format!("{two}[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 10.0\n"),
            "bad.toml:13:1: drives: needs 2 entries (hub, then each joint), got 1",
        ),
        (
            "drive kind",
            format!("{LINK}[[drives]]\nkind = \"brake\"\n"),
            "bad.toml:8:8: drives[1].kind: must be one of free, servo, locked; got \"brake\"",
        ),
        (
            "servo without gain",
            format!("{LINK}[[drives]]\nkind = \"servo\"\n"),
            "bad.toml:7:1: drives[1].stiffness_nm_rad: a servo needs its proportional gain k_p > 0",
        ),
        (
            "servo gain zero",
            format!("{LINK}[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 0.0\n"),
            "bad.toml:9:20: drives[1].stiffness_nm_rad: must be in (0, 1000000000000], got 0",
        ),
        (
            "negative servo damping",
            format!("{LINK}[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 5.0\ndamping_nms_rad = -1.0\n"),
            "bad.toml:10:19: drives[1].damping_nms_rad: must be in [0, 1000000000000], got -1",
        ),
        (
            "gain on a free drive",
            format!("{LINK}[[drives]]\nkind = \"free\"\nstiffness_nm_rad = 5.0\n"),
            "bad.toml:9:20: drives[1].stiffness_nm_rad: applies to servo drives only, not \"free\"",
        ),
        (
            "servo on a clamped hub",
            format!("{LINK}[hub]\nclamped = true\n[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 5.0\n"),
            "bad.toml:9:1: drives[1].kind: a clamped hub is already locked: its drive must be \"free\" or \"locked\"",
        ),
        (
            "torque on a locked joint",
            format!(
                "{two}[[drives]]\nkind = \"free\"\n[[drives]]\nkind = \"locked\"\n[[torques]]\nprofile = \"none\"\n[[torques]]\nprofile = \"sine\"\n"
            ),
            "bad.toml:19:1: torques[2]: a locked drive holds its joint: profile must be \"none\"",
        ),
        (
            "unknown model",
            format!("{LINK}[simulation]\nmodel = \"non-linear\"\n"),
            "bad.toml:8:9: simulation.model: must be one of linear, nonlinear; got \"non-linear\"",
        ),
        (
            "nonlinear rigid feed-forward with a free joint",
            format!(
                "{two}[[drives]]\nkind = \"servo\"\nstiffness_nm_rad = 50.0\nfeedforward = \"rigid\"\nmove = {{ angle_rad = 0.5, duration_s = 1.0 }}\n[[drives]]\nkind = \"free\"\n[simulation]\nmodel = \"nonlinear\"\n"
            ),
            "bad.toml:21:9: simulation.model: \"nonlinear\" with feedforward = \"rigid\" needs every moving actuator to be a servo, and actuator 2 is free (use the linear model, or drive it by a servo)",
        ),
        (
            "gravity with a free joint in the linear model",
            format!("{LINK}[gravity]\nacceleration_m_s2 = 9.81\n"),
            "bad.toml:7:1: gravity: actuator 1 is free: under gravity the linear model needs every joint held; give it a [[drives]] entry of kind \"servo\" or \"locked\", or set [simulation] model = \"nonlinear\"",
        ),
        (
            "pareto with a mass bound",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\nmass_max_kg = [0.3]\npareto = {{ mass_from = 0.6, mass_to = 1.4, points = 5 }}\n"
            ),
            "bad.toml:11:10: optimization.pareto: levels multiply each link's initial mass: give mass = \"initial\", not mass_max_kg",
        ),
        (
            "pareto levels reversed",
            format!(
                "{LINK}[optimization]\ndiameter_min_m = 0.005\ndiameter_max_m = 0.02\npareto = {{ mass_from = 1.4, mass_to = 0.6, points = 5 }}\n"
            ),
            "bad.toml:10:39: optimization.pareto.mass_to: must be > mass_from = 1.4, got 0.6",
        ),
        (
            "no links",
            "[hub]\ninertia_kg_m2 = 1.0\n".to_string(),
            "bad.toml:1:1: (top level): missing key `links`",
        ),
    ];
    let mut failures = Vec::new();
    for (kind, text, expected) in &cases {
        let got = error(text);
        if got != *expected {
            failures.push(format!("{kind}:\n  expected {expected}\n  got      {got}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The nonlinear model carries the weight of a free arm.
    let free = format!("{LINK}[gravity]\nacceleration_m_s2 = 9.81\n[simulation]\nmodel = \"nonlinear\"\n");
    assert!(Problem::parse(Path::new("ok.toml"), &free).is_ok());
}

/// The full message shows the source line and a caret under the value.
#[test]
fn message_shows_the_source_line_with_a_caret() {
    let e = Problem::parse(Path::new("bad.toml"), &with("elements = 4", "elements = -3")).unwrap_err();
    let expected = "bad.toml:3:12: links[1].elements: must be in 1..=2000, got -3\n  |\n3 | elements = -3\n  |            ^";
    assert_eq!(e.to_string(), expected);
}
