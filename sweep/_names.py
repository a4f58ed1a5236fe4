"""Names, units and long names of everything the package reads, writes or shows.

This is the bottom layer: plain tables, no imports from the rest of the package.  The
kernels' integer codes are positions in these tuples, the file writer takes its CF
attributes from them, the CLI its help and the plots their labels; every count is
derived from a table here, never typed.
"""

#: Model parameters in the paper's order: name -> (units, long name).
PARAMETERS: dict[str, tuple[str, str]] = {
    "m": ("kg", "mass"),
    "k1": ("N/m", "stiffness of spring 1"),
    "k2": ("N/m", "stiffness of spring 2"),
    "l": ("m", "clearance"),
    "c": ("N s/m", "viscous damping"),
    "ffmax": ("N", "largest dry friction force"),
    "f0": ("N", "forcing amplitude"),
    "omega": ("rad/s", "forcing frequency"),
}

#: Default values of the parameters: the paper's first case.
PARAMETER_DEFAULTS: dict[str, float] = {"m": 1.0, "k1": 4.0, "k2": 4.0, "l": 1.0, "c": 0.0,
                                        "ffmax": 0.0, "f0": 0.0, "omega": 0.0}
assert tuple(PARAMETER_DEFAULTS) == tuple(PARAMETERS)

#: Compressions of a streamed sweep's per-cycle variables (``stream.COMPRESSIONS``), the
#: default first.
COMPRESSION_NAMES: tuple[str, ...] = ("zstd", "zlib", "none")
DEFAULT_COMPRESSION = COMPRESSION_NAMES[0]

#: The steppers, by name (``sweep.METHODS`` gives their kernel codes).
METHOD_NAMES: tuple[str, ...] = ("exact", "rk4")

#: Package (distribution) name recorded in the ``source`` attribute of every file.
DISTRIBUTION = "gapvib"

#: The initial state of a run.
INITIAL_STATE: dict[str, tuple[str, str]] = {
    "x0": ("m", "initial displacement"),
    "v0": ("m/s", "initial velocity"),
}

#: Every input a sweep can vary, in the column order of the kernels' case table.
INPUTS: dict[str, tuple[str, str]] = PARAMETERS | INITIAL_STATE
CASE_COLUMNS: tuple[str, ...] = tuple(INPUTS)
#: Fields of the model record the kernels take (the first columns of a case row).
MODEL_FIELDS: tuple[str, ...] = tuple(PARAMETERS)

#: Time histories: name -> (units, long name).
HISTORY: dict[str, tuple[str, str]] = {
    "x": ("m", "displacement"),
    "v": ("m/s", "velocity"),
    "a": ("m/s2", "acceleration"),
}
#: The force of a run driven by a sampled force, on the same time axis.
FORCE_HISTORY: dict[str, tuple[str, str]] = {"f": ("N", "external force on the mass")}

#: Event kinds; a kind's kernel code is its position here.
EVENT_KINDS: tuple[str, ...] = (
    "start", "start_turn", "start_stick", "turn", "stick",
    "cross_l_up", "cross_l_down", "cross_0_up", "cross_0_down", "end", "release",
)
#: The events that are turning points of the cycle metrics (``docs/numerical-methods.md``).
TURNING_POINTS: tuple[str, ...] = ("start_turn", "turn", "stick")

#: Outcomes of a run, the first that applies; a status's kernel code is its position.
STATUSES: tuple[str, ...] = ("escaped", "stuck", "creeping", "cycle_limit", "moving")

#: Per-cycle outputs, in the order the kernels fill them: name -> (units, long name).
PER_CYCLE: dict[str, tuple[str, str]] = {
    "period": ("s", "time from maximum i to maximum i+1"),
    "amplitude": ("m", "(x_max - following x_min) / 2"),
    "x_max": ("m", "maximum i of x (a turning point)"),
    "x_min": ("m", "first minimum of x after maximum i"),
    "penetration_1": ("m", "largest penetration into spring 1 in the cycle"),
    "penetration_2": ("m", "largest penetration into spring 2 in the cycle"),
    "impact_speed_1": ("m/s", "speed at the first entry into spring 1 in the cycle"),
    "impact_speed_2": ("m/s", "speed at the first entry into spring 2 in the cycle"),
}
#: Per-run summaries beside the per-cycle outputs.
RUN_SUMMARY: dict[str, tuple[str, str]] = {
    "n_cycles": ("1", "number of complete cycles"),
    "rest_time": ("s", "time the motion stops for good"),
    "rest_position": ("m", "position of rest, or the limit of a creep"),
    "status": ("", "outcome of the run: " + ", ".join(STATUSES)),
    "event_limit_hit": ("1", "1 where the run hit the event bound"),
}

#: Outputs of one forced steady state, in kernel order: name -> (units, long name).
STEADY_OUTPUTS: dict[str, tuple[str, str]] = {
    "amplitude": ("m", "steady-state amplitude (max - min) / 2 of x over one response "
                       "period"),
    "x_max": ("m", "largest x over one response period"),
    "x_min": ("m", "smallest x over one response period"),
    "penetration_1": ("m", "largest penetration into spring 1 (x - l)"),
    "penetration_2": ("m", "largest penetration into spring 2 (-x)"),
    "period_ratio": ("1", "response period / forcing period (NaN: no steady state "
                          "found)"),
    "stick_fraction": ("1", "fraction of the response period spent stuck"),
    "turns_per_period": ("1", "velocity zeros (turns and sticks) per forcing period"),
    "periods_run": ("1", "forcing periods run at this step (transient included)"),
}

#: A periodic orbit found by shooting, beyond the steady-state outputs: name -> (units,
#: long name).
ORBIT_OUTPUTS: dict[str, tuple[str, str]] = {
    "orbit_x0": ("m", "x of the periodic orbit at forcing phase 0"),
    "orbit_v0": ("m/s", "v of the periodic orbit at forcing phase 0"),
    "multiplier_real": ("1", "Floquet multiplier, real part (largest modulus first)"),
    "multiplier_imag": ("1", "Floquet multiplier, imaginary part"),
    "stable": ("1", "1 when every multiplier is inside the unit circle (a family's "
                    "multiplier 1 aside)"),
    "family": ("1", "1 when the orbit never touches a spring: shifted in x it stays an "
                    "orbit"),
    "family_shift_min": ("m", "most negative shift in x of a family orbit that stays one"),
    "family_shift_max": ("m", "most positive shift in x of a family orbit that stays one"),
    "newton_iterations": ("1", "Newton iterations on the stroboscopic map"),
    "newton_residual": ("1", "|P(z) - z| at the solution over the amplitude (v over "
                             "omega)"),
}

#: Special points a branch of periodic orbits reports.
SPECIAL_POINTS: tuple[str, ...] = ("fold", "period_doubling", "branch_point", "grazing_1",
                                   "grazing_2", "stick_onset", "family_end")
#: Special points a curve in two parameters can follow.
CURVE_KINDS: tuple[str, ...] = ("fold", "period_doubling", "family_end", "grazing_1",
                                "grazing_2")
#: Codimension-two points reported on a curve.
CURVE_POINTS: tuple[str, ...] = ("cusp", "turn", "fold", "period_doubling", "grazing_1",
                                 "grazing_2", "stick_onset")

#: Why a branch ended: code -> meaning.
BRANCH_ENDS: dict[str, str] = {
    "stop": "the parameter left [start, stop]",
    "isola": "the branch returned to its first point (an isola)",
    "retrace": "the branch came back along points it had passed (it was stopped there "
               "rather than traced twice)",
    "max_points": "max_points was reached",
    "corrector": "the corrector failed at the smallest step",
}
#: Why a curve ended: code -> meaning.
CURVE_ENDS: dict[str, str] = {
    "stop": "the second parameter left [start, stop]",
    "bound": "a parameter left the values it can take (> 0, or >= 0 for l, c, ffmax, k1, "
             "k2)",
    "isola": "the curve returned to its first point",
    "max_points": "max_points was reached",
    "corrector": "the corrector failed at the smallest step",
}

#: The share of starts of a basins or attractors file that settled on nothing.
_UNRESOLVED = ("1", "share of the starts that settled on no orbit of order <= max_order")
#: Variables of a kind of file beyond the tables above: kind -> name -> (units, long
#: name); units "" for a text variable (it gets none).
FILE_VARIABLES: dict[str, dict[str, tuple[str, str]]] = {
    "simulation": {
        "event_time": ("s", "time of event"),
        "event_kind": ("", "kind of event: " + ", ".join(EVENT_KINDS)),
        "event_x": ("m", "displacement at event"),
        "event_v": ("m/s", "velocity at event"),
        "steady_poincare_x": ("m", "stroboscopic x of the steady state"),
        "steady_poincare_v": ("m/s", "stroboscopic v of the steady state"),
    },
    "response": {
        "poincare_x": ("m", "stroboscopic x at t = n 2 pi / omega (Poincare section), "
                            "oldest first"),
        "poincare_v": ("m/s", "stroboscopic v at t = n 2 pi / omega"),
        "largest_lyapunov": ("1/s", "largest Lyapunov exponent over the periods run on "
                                    "from the steady state (> 0: chaos)"),
        "direction": ("", "sweep direction (up, down)"),
    },
    "branch": {
        "newton_iterations": ("1", "corrector iterations at this point (-1: past the "
                                   "branch's end)"),
        "special": ("", "special points: " + ", ".join(SPECIAL_POINTS)
                    + " (space-separated; empty: an ordinary point)"),
        "points": ("1", "points on the branch"),
        "branch_end": ("", "why the branch ended: " + "; ".join(
            f"{k}: {v}" for k, v in BRANCH_ENDS.items())),
        "point": ("", "point index along the branch"),
    },
    "curve": {
        "special": ("", "codimension-two points on the curve: " + ", ".join(CURVE_POINTS)
                    + " (space-separated; empty: an ordinary point)"),
        "points": ("1", "points on the curve"),
        "start_point": ("1", "index of the point the curve was started from"),
        "curve_end": ("", "why the curve ended at its first and its last point (start: "
                          "the curve was followed one way): " + "; ".join(
                              f"{k}: {v}" for k, v in CURVE_ENDS.items())),
        "point": ("", "point index along the curve"),
        "curve_kind": ("", "the kind of each curve: " + ", ".join(CURVE_KINDS)),
        "curve": ("", "curve index"),
    },
    "basins": {
        "basin": ("1", "label of the attractor the run from (x0, v0) settled on, whose "
                       "basin holds the start (-1: no orbit of order <= max_order "
                       "repeated within max_periods)"),
        "attractor_kind": ("", "kind of attractor: orbit (touches a spring), family (never "
                               "does; its members are one attractor whatever their "
                               "shift), rest (stuck for good)"),
        "attractor_order": ("1", "period of the attractor in forcing periods"),
        "attractor_amplitude": ("m", "amplitude (max - min) / 2 of x on the attractor"),
        "attractor_poincare_x": ("m", "stroboscopic x of the attractor's orbit, solved by "
                                      "shooting (NaN past its order)"),
        "attractor_poincare_v": ("m/s", "stroboscopic v of the attractor's orbit"),
        "attractor_orbit_x": ("m", "x along the attractor's orbit over its period from "
                                   "forcing phase 0 (NaN after)"),
        "attractor_orbit_v": ("m/s", "v along the attractor's orbit"),
        "attractor_impacts_1": ("1", "1 when the attractor enters spring 1 (x > l)"),
        "attractor_impacts_2": ("1", "1 when the attractor enters spring 2 (x < 0)"),
        "attractor_stable": ("1", "1: both Floquet multipliers inside the unit circle (a "
                                  "family's 1 aside); 0: not; -1: shooting did not "
                                  "converge"),
        "attractor_lyapunov": ("1/s", "largest Lyapunov exponent, ln |mu| / (p T) of the "
                                      "largest Floquet multiplier"),
        "basin_fraction": ("1", "share of the starts that settle on the attractor"),
        "basin_fraction_stderr": ("1", "binomial standard error of the basin fraction, "
                                       "sqrt(f (1 - f) / n)"),
        "unresolved_fraction": _UNRESOLVED,
    },
    "attractors": {
        "attractors": ("1", "attractors found from the starts of the cell (a lower bound: a "
                            "small basin may hold none of them)"),
        "orbits_of_order_1": ("1", "attractors of one forcing period among them"),
        "largest_lyapunov": ("1/s", "largest Lyapunov exponent of the cell's attractors and "
                                    "of its starts that settled on no orbit (> 0: chaos)"),
        "unresolved_fraction": _UNRESOLVED,
        "amplitude_max": ("m", "largest amplitude among the cell's attractors"),
        "amplitude_min": ("m", "smallest amplitude among the cell's attractors"),
        "highest_order": ("1", "highest period among the cell's attractors, in forcing "
                               "periods"),
    },
    "lyapunov": {
        "lyapunov": ("1/s", "Lyapunov exponent, largest first (-inf: the tangent space "
                            "collapsed in a stick)"),
        "lyapunov_stderr": ("1/s", "standard error of the exponent: the largest of the "
                                   "spread of its blocks, the range of its running sum "
                                   "and the difference of the run's halves (0 for an "
                                   "exact -inf)"),
        "stick_periods": ("1", "forcing periods of the run with a stick in them"),
        "x_end": ("m", "x at the end of the run (forcing phase 0)"),
        "v_end": ("m/s", "v at the end of the run (forcing phase 0)"),
    },
    "sweep": {
        "map_period": ("s", "period at a given amplitude, pooled over x0"),
        "map_amplitude": ("m", "amplitude"),
    },
}

#: File kinds (global attribute ``kind``) this package writes.
FILE_KINDS: tuple[str, ...] = ("simulation", "sweep", "response", "branch", "curve",
                               "lyapunov", "basins", "attractors")

#: The time axis of every history: plain seconds from the start of the run, named ``t``
#: (as in a CSV header and scipy's ``solve_ivp``), so that ``xarray.open_dataset`` reads
#: it as floats; CF checkers take a variable named ``time``, or one with the standard
#: name ``time``, for a calendar axis.  Files written before kept it as ``time`` in
#: seconds since 1970-01-01 (``sweep.io.open_file`` renames it).
TIME = "t"
TIME_ATTRS: dict[str, str] = {"units": "s", "long_name": "time from the start"}

#: Index dimensions: name -> long name (no units: an index counts, it measures nothing).
#: Every long name that labels an axis fits xarray's own labels ("long name [units]",
#: which it wraps past 30 characters and a default figure then cuts).
INDEX_DIMS: dict[str, str] = {
    "cycle": "cycle (one per maximum)",
    "event": "event index",
    "case": "case",
    "strobe": "stroboscopic sample index",
    "multiplier": "Floquet multiplier",
    "exponent": "Lyapunov exponent",
    "attractor": "attractor label",
    "orbit_sample": "sample along the orbit",
}


def attrs(name: str, kind: str | None = None) -> dict[str, str]:
    """CF attributes ``units`` and ``long_name`` of a named quantity (in a file of
    ``kind``, where ``FILE_VARIABLES`` gives it a meaning of its own)."""
    for table in (FILE_VARIABLES.get(kind, {}), INPUTS, HISTORY, FORCE_HISTORY, PER_CYCLE,
                  RUN_SUMMARY, STEADY_OUTPUTS, ORBIT_OUTPUTS):
        if name in table:
            unit, long_name = table[name]
            # words and indices carry no units (xarray would label them "[1]")
            return ({"units": unit} if unit else {}) | {"long_name": long_name}
    if name in INDEX_DIMS:
        return {"long_name": INDEX_DIMS[name]}
    raise KeyError(f"no units and long name for {name!r}")


def unit(name: str) -> str:
    """Units of an input (``""`` for a name that is not one)."""
    return INPUTS.get(name, ("", ""))[0]


def label(name: str) -> str:
    """An axis label: ``name [units]``."""
    u = unit(name)
    return f"{name} [{u}]" if u else name


def units_summary(names) -> str:
    """One attribute string listing the units of ``names``: ``m [kg]; k1 [N/m]; ...``."""
    return "; ".join(f"{n} [{unit(n)}]" for n in names)

#: Defaults of a run (``sweep.simulate``, ``sweep.run``, ``sweep simulate``): the paper's
#: first case starts at rest at x0 = 3 m.
RUN_DEFAULTS = {"x0": 3.0, "v0": 0.0, "t_end": 30.0, "dt": 1e-3, "method": "exact"}
#: Default cycle limit of a sweep (``[run] max_cycles``).
DEFAULT_MAX_CYCLES = 100
#: Where each chain of a frequency response starts by default.
RESPONSE_START = {"x0": 0.0, "v0": 0.0}
#: Defaults of Lyapunov exponents (``sweep.lyapunov``): periods averaged, periods run
#: before, blocks of the standard error; and the periods of the largest exponent at each
#: step of a response given ``sweep response --lyapunov`` without a number.
LYAPUNOV_DEFAULTS = {"periods": 1000, "transient": 200, "blocks": 20, "response": 200}
#: Defaults of basins of attraction (``sweep.basins``) beyond those of a response: how
#: close (relative to the amplitude) two runs' stroboscopic points must be to be one
#: attractor.
BASINS_DEFAULTS = {"group_tolerance": 1e-4}
#: Defaults of the ``[run]`` keys of a frequency response.
RESPONSE_DEFAULTS = {"transient": 20, "tolerance": 1e-8, "max_periods": 2000,
                     "max_order": 8, "poincare": 32}
#: Defaults of a periodic orbit by shooting (``sweep.periodic_orbit``).
ORBIT_DEFAULTS = {"tolerance": 1e-12, "max_iterations": 100, "warm_up": 30}
