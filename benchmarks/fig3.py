"""Fig. 3 of the paper again: cost of the dynamic model of a planar chain with 2..10 DOF, per tool.

The paper (Section 2.3, Fig. 3) compared Robotics toolbox, PMT, SD/FAST and SimMechanics on planar chains
of 2, 3, … 10 DOF and found the symbolic code of SD/FAST orders of magnitude faster. Here the same chain
(:mod:`benchmarks.chains`) is modelled by

1. ``jumpbot_pin``: this project's :class:`~jumpbot_pin.PlanarModel` (``load_planar`` on the chain's URDF),
2. ``pinocchio``: bare Pinocchio ``crba`` / ``rnea`` / ``aba``,
3. ``textbook``: a textbook recursive Newton–Euler in numpy (:mod:`benchmarks.textbook_rnea`, the
   Robotics-toolbox way),
4. ``sympy``: closed-form equations derived with sympy (Lagrange) and lambdified in joint coordinates
   (:mod:`benchmarks.symbolic`, the SD/FAST way done naively: the expanded expressions grow as n⁴),
5. ``sympy_codegen``: the same derivation printed as straight-line Python with common subexpressions and
   the change to joint coordinates done by suffix sums (O(n²) code, closer to what SD/FAST generates),
6. ``mujoco``: MuJoCo, when importable (``mj_crb`` + ``mj_fullM`` / ``mj_inverse`` / ``mj_forward``),

and each is timed for the mass matrix H(q), inverse dynamics τ(q, q̇, q̈) and forward dynamics q̈(q, q̇, τ),
called from Python. Every tool's results are checked equal to bare Pinocchio's (to 1e-9, relative to the
size of the result) on random states before any timing. Times are medians over repeated runs in which all
tools and functions are interleaved, so their ratios are measured side by side.
"""

from __future__ import annotations

import json
import random
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from . import environment, environment_line
from .chains import DEFAULT_CHAIN, ChainParameters, chain_mjcf, chain_model, chain_urdf, random_state
from .symbolic import generated_chain, symbolic_chain
from .textbook_rnea import TextbookChain

__all__ = [
    "FUNCTIONS",
    "TOLERANCE",
    "AgreementError",
    "Record",
    "Tool",
    "chain_tools",
    "check_agreement",
    "measure",
    "time_interleaved",
    "plot",
    "markdown_table",
    "last_records",
    "main",
]

FUNCTIONS = ("mass_matrix", "inverse_dynamics", "forward_dynamics")
FUNCTION_LABELS = {
    "mass_matrix": "mass matrix H(q)",
    "inverse_dynamics": "inverse dynamics τ(q, q̇, q̈)",
    "forward_dynamics": "forward dynamics q̈(q, q̇, τ)",
}
#: agreement required between every tool and bare Pinocchio: |x − x_pin|∞ ≤ TOLERANCE · max(1, |x_pin|∞)
TOLERANCE = 1e-9
DEFAULT_OUT = Path(__file__).resolve().parent


class AgreementError(AssertionError):
    """A tool's result differs from bare Pinocchio's; carries both arrays."""

    def __init__(self, tool: str, function: str, n: int, value: np.ndarray, reference: np.ndarray) -> None:
        self.tool, self.function, self.n = tool, function, n
        self.value, self.reference = value, reference
        error = float(np.max(np.abs(value - reference)))
        super().__init__(
            f"{tool}.{function} differs from pinocchio for n = {n} by {error:.3g}:\n"
            f"{tool}:\n{value}\npinocchio:\n{reference}"
        )


@dataclass(frozen=True)
class Tool:
    """One modelling tool: three callables over plain arrays, (q) -> H, (q, v, a) -> τ, (q, v, τ) -> q̈."""

    name: str
    mass_matrix: Callable
    inverse_dynamics: Callable
    forward_dynamics: Callable
    note: str = ""

    @classmethod
    def of(cls, name: str, model, note: str = "") -> Tool:
        """The tool whose three callables are ``model``'s methods of the same names."""
        return cls(name, model.mass_matrix, model.inverse_dynamics, model.forward_dynamics, note)


@dataclass(frozen=True)
class Record:
    """Median cost of one function of one tool on the n-link chain (s per call), with its spread."""

    n: int
    tool: str
    function: str
    seconds: float
    q1: float
    q3: float
    calls_per_run: int
    runs: int


@dataclass
class Fig3Result:
    """Everything one run of part A measured."""

    records: list[Record]
    derivation_time: dict[int, float]
    lambdify_time: dict[int, float]
    codegen_time: dict[int, float] = field(default_factory=dict)
    skipped: list[str] = field(default_factory=list)
    max_error: dict[str, float] = field(default_factory=dict)


_LAST: Fig3Result | None = None


def last_records() -> Fig3Result | None:
    """Result of the latest :func:`measure` in this process (for :mod:`benchmarks.growth`), or None."""
    return _LAST


# -- the tools ----------------------------------------------------------------------------------------------
def _pinocchio_tool(n: int, params: ChainParameters) -> Tool:
    model = chain_model(n, params)
    data = model.createData()
    return Tool(
        "pinocchio",
        lambda q: pin.crba(model, data, q),
        lambda q, v, a: pin.rnea(model, data, q, v, a),
        lambda q, v, tau: pin.aba(model, data, q, v, tau),
        "crba / rnea / aba",
    )


def _project_tool(n: int, params: ChainParameters) -> Tool:
    from jumpbot_pin import load_planar

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"planar_chain_{n}.urdf"
        path.write_text(chain_urdf(n, params), encoding="utf-8")
        planar = load_planar(path, plane=(0, 2))
    return Tool.of("jumpbot_pin", planar, "PlanarModel (load_planar)")


def _textbook_tool(n: int, params: ChainParameters) -> Tool:
    chain = TextbookChain(n, params)
    return Tool.of("textbook", chain, "numpy RNEA; H by n RNEA calls")


def _sympy_tool(n: int, params: ChainParameters) -> Tool:
    chain = symbolic_chain(n, params)
    return Tool.of("sympy", chain, "Lagrange, lambdified (math, cse)")


def _codegen_tool(n: int, params: ChainParameters) -> Tool:
    chain = generated_chain(n, params)
    return Tool.of("sympy_codegen", chain, "Lagrange, cse + generated Python (math)")


def _mujoco_tool(n: int, params: ChainParameters) -> Tool:
    import mujoco

    model = mujoco.MjModel.from_xml_string(chain_mjcf(n, params))
    data = mujoco.MjData(model)
    dense = np.zeros((model.nv, model.nv))

    def mass_matrix(q):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        mujoco.mj_fullM(model, data, dense)
        return dense.copy()

    def inverse_dynamics(q, v, a):
        data.qpos[:] = q
        data.qvel[:] = v
        data.qacc[:] = a
        mujoco.mj_inverse(model, data)
        return data.qfrc_inverse.copy()

    def forward_dynamics(q, v, tau):
        data.qpos[:] = q
        data.qvel[:] = v
        data.qfrc_applied[:] = tau
        mujoco.mj_forward(model, data)
        return data.qacc.copy()

    return Tool(
        "mujoco", mass_matrix, inverse_dynamics, forward_dynamics, "mj_crb+mj_fullM / mj_inverse / mj_forward"
    )


_BUILDERS = {
    "jumpbot_pin": _project_tool,
    "pinocchio": _pinocchio_tool,
    "textbook": _textbook_tool,
    "sympy": _sympy_tool,
    "sympy_codegen": _codegen_tool,
    "mujoco": _mujoco_tool,
}
TOOL_NAMES = tuple(_BUILDERS)


def mujoco_available() -> bool:
    """True when MuJoCo's Python bindings import."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def chain_tools(
    n: int, params: ChainParameters = DEFAULT_CHAIN, names: Sequence[str] = TOOL_NAMES
) -> list[Tool]:
    """The tools named in ``names`` for the n-link chain (MuJoCo left out when it does not import)."""
    unknown = set(names) - set(_BUILDERS)
    if unknown:
        raise ValueError(f"unknown tools {sorted(unknown)}; choose from {TOOL_NAMES}")
    return [_BUILDERS[name](n, params) for name in names if name != "mujoco" or mujoco_available()]


# -- agreement ----------------------------------------------------------------------------------------------
def check_agreement(
    tools: Sequence[Tool], n: int, rng: np.random.Generator, states: int = 5, tolerance: float = TOLERANCE
) -> dict[str, float]:
    """Check every tool against bare Pinocchio on ``states`` random states; raise :class:`AgreementError`.

    Returns:
        the largest relative deviation seen per tool.
    """
    model = chain_model(n)
    data = model.createData()
    worst: dict[str, float] = {tool.name: 0.0 for tool in tools}
    for _ in range(states):
        q, v, a = random_state(n, rng)
        tau = pin.rnea(model, data, q, v, a).copy() + rng.uniform(-1.0, 1.0, n)
        reference = {
            "mass_matrix": np.array(pin.crba(model, data, q)),
            "inverse_dynamics": np.array(pin.rnea(model, data, q, v, a)),
            "forward_dynamics": np.array(pin.aba(model, data, q, v, tau)),
        }
        args = {"mass_matrix": (q,), "inverse_dynamics": (q, v, a), "forward_dynamics": (q, v, tau)}
        for tool in tools:
            for function in FUNCTIONS:
                value = np.array(getattr(tool, function)(*(x.copy() for x in args[function])), dtype=float)
                ref = reference[function]
                if value.shape != ref.shape:
                    raise AgreementError(tool.name, function, n, value, ref)
                scale = max(1.0, float(np.max(np.abs(ref))))
                error = float(np.max(np.abs(value - ref))) / scale
                if not error <= tolerance:  # also catches NaN
                    raise AgreementError(tool.name, function, n, value, ref)
                worst[tool.name] = max(worst[tool.name], error)
    return worst


# -- timing -------------------------------------------------------------------------------------------------
def time_interleaved(
    calls: dict[tuple, Callable[[], object]], runs: int, target: float, seed: int = 0
) -> dict[tuple, tuple[float, float, float, int]]:
    """Median, first and third quartile of the cost per call (s) of each zero-argument callable.

    Each callable is first calibrated to a batch of about ``target`` seconds; then ``runs`` rounds each
    time one batch of every callable, in a fresh random order per round (interleaved, so slow drifts of
    the machine hit all of them alike).

    Returns:
        key -> (median, q1, q3, calls per batch).
    """
    perf = time.perf_counter
    batch: dict[tuple, int] = {}
    for key, call in calls.items():
        call()
        count, elapsed = 1, 0.0
        while True:
            start = perf()
            for _ in range(count):
                call()
            elapsed = perf() - start
            if elapsed >= target / 4 or count >= 1 << 20:
                break
            count *= 4
        batch[key] = max(1, int(count * target / max(elapsed, 1e-9)))
    samples: dict[tuple, list[float]] = {key: [] for key in calls}
    order = list(calls)
    shuffle = random.Random(seed).shuffle
    for _ in range(runs):
        shuffle(order)
        for key in order:
            call, count = calls[key], batch[key]
            start = perf()
            for _ in range(count):
                call()
            samples[key].append((perf() - start) / count)
    out = {}
    for key, values in samples.items():
        q1, med, q3 = np.percentile(values, [25, 50, 75])
        out[key] = (float(med), float(q1), float(q3), batch[key])
    return out


def measure(
    ns: Sequence[int] = range(2, 11),
    runs: int = 15,
    target: float = 2e-3,
    params: ChainParameters = DEFAULT_CHAIN,
    names: Sequence[str] = TOOL_NAMES,
    seed: int = 20261214,
) -> Fig3Result:
    """Check, then time, every tool and function for each chain length in ``ns`` (see module docstring)."""
    global _LAST
    rng = np.random.default_rng(seed)
    records: list[Record] = []
    derivation, lambdify, codegen = {}, {}, {}
    max_error: dict[str, float] = {}
    skipped = [] if ("mujoco" not in names or mujoco_available()) else ["mujoco (not installed)"]
    for n in ns:
        tools = chain_tools(n, params, names)
        if "sympy" in names:
            chain = symbolic_chain(n, params)
            derivation[n], lambdify[n] = chain.derivation_time, chain.lambdify_time
        if "sympy_codegen" in names:
            codegen[n] = generated_chain(n, params).lambdify_time
        for tool, error in check_agreement(tools, n, rng).items():
            max_error[tool] = max(max_error.get(tool, 0.0), error)
        q, v, a = random_state(n, rng)
        tau = rng.uniform(-1.0, 1.0, n)
        args = {"mass_matrix": (q,), "inverse_dynamics": (q, v, a), "forward_dynamics": (q, v, tau)}
        calls = {}
        for tool in tools:
            for function in FUNCTIONS:
                fn, fargs = getattr(tool, function), args[function]
                calls[(tool.name, function)] = lambda fn=fn, fargs=fargs: fn(*fargs)
        timed = time_interleaved(calls, runs, target, seed=n)
        for (tool_name, function), (med, q1, q3, count) in timed.items():
            records.append(Record(n, tool_name, function, med, q1, q3, count, runs))
    _LAST = Fig3Result(records, derivation, lambdify, codegen, skipped, max_error)
    return _LAST


# -- output -------------------------------------------------------------------------------------------------
def _series(records: Sequence[Record], tool: str, function: str) -> tuple[list[int], list[float]]:
    rows = sorted((r.n, r.seconds) for r in records if r.tool == tool and r.function == function)
    return [n for n, _ in rows], [s for _, s in rows]


def _tools_in(records: Sequence[Record]) -> list[str]:
    present = {r.tool for r in records}
    return [name for name in TOOL_NAMES if name in present]


def markdown_table(result: Fig3Result) -> str:
    """Cost per call (µs) per function and tool for each n, then ratios to bare Pinocchio, in Markdown."""
    records = result.records
    ns = sorted({r.n for r in records})
    by_key = {(r.n, r.tool, r.function): r.seconds for r in records}
    lines = ["| function | tool | " + " | ".join(f"n={n}" for n in ns) + " |"]
    lines.append("|---|---|" + "---:|" * len(ns))
    for function in FUNCTIONS:
        for tool in _tools_in(records):
            cells = [f"{by_key[(n, tool, function)] * 1e6:.3g}" for n in ns]
            lines.append(f"| {FUNCTION_LABELS[function]} | {tool} | " + " | ".join(cells) + " |")
    lines += ["", f"Times in µs per call from Python (median). Ratio to bare Pinocchio at n = {ns[-1]}:", ""]
    tools = _tools_in(records)
    lines.append("| function | " + " | ".join(tools) + " |")
    lines.append("|---|" + "---:|" * len(tools))
    for function in FUNCTIONS:
        base = by_key[(ns[-1], "pinocchio", function)]
        cells = [f"{by_key[(ns[-1], tool, function)] / base:.3g}" for tool in tools]
        lines.append(f"| {FUNCTION_LABELS[function]} | " + " | ".join(cells) + " |")
    if result.derivation_time:
        lines += [
            "",
            "sympy derivation + lambdify (+ straight-line code generation), s: "
            + ", ".join(
                f"n={n}: {result.derivation_time[n]:.2f} + {result.lambdify_time[n]:.2f}"
                + (f" (+ {result.codegen_time[n]:.2f})" if n in result.codegen_time else "")
                for n in sorted(result.derivation_time)
            ),
        ]
    return "\n".join(lines)


_STYLE = {
    "jumpbot_pin": dict(marker="o", color="tab:blue"),
    "pinocchio": dict(marker="s", color="tab:green"),
    "textbook": dict(marker="^", color="tab:red"),
    "sympy": dict(marker="D", color="tab:purple"),
    "sympy_codegen": dict(marker="P", color="tab:brown"),
    "mujoco": dict(marker="v", color="tab:orange"),
}


def plot(result: Fig3Result, path: Path, title_suffix: str = "") -> Path:
    """Log-scale cost per call vs DOF, one panel per function, one line per tool (like the paper's Fig. 3)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), sharey=True)
    for ax, function in zip(axes, FUNCTIONS, strict=True):
        for tool in _tools_in(result.records):
            ns, secs = _series(result.records, tool, function)
            ax.semilogy(ns, np.array(secs) * 1e6, label=tool, **_STYLE.get(tool, {}))
        ax.set_title(FUNCTION_LABELS[function])
        ax.set_xlabel("degrees of freedom n")
        ax.grid(True, which="both", alpha=0.3)
    return finish_figure(fig, axes, "Cost of the dynamic model of a planar n-link chain" + title_suffix, path)


def finish_figure(fig, axes, title: str, path: Path) -> Path:
    """Label, title and write a row of log-scale cost plots to ``path``; returns it."""
    import matplotlib.pyplot as plt

    axes[0].set_ylabel("time per call from Python, µs")
    axes[0].legend()
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def save_json(result: Fig3Result, path: Path) -> Path:
    """Machine-readable results beside the picture: environment, records, derivation times, errors."""
    payload = {
        "environment": environment(),
        "tolerance": TOLERANCE,
        "records": [asdict(r) for r in result.records],
        "sympy_derivation_s": result.derivation_time,
        "sympy_lambdify_s": result.lambdify_time,
        "sympy_codegen_s": result.codegen_time,
        "max_relative_error_vs_pinocchio": result.max_error,
        "skipped": result.skipped,
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=1), encoding="utf-8")
    return path


def main(quick: bool = False, out_dir: Path | str | None = None) -> Fig3Result:
    """Run part A: check, time, print the table, write ``fig3.png`` and ``fig3.json`` to ``out_dir``.

    ``out_dir`` defaults to the ``benchmarks`` folder (``out/benchmarks-quick`` in quick mode, so a smoke
    run never overwrites the committed figure).
    """
    if out_dir is None:
        out_dir = DEFAULT_OUT if not quick else Path("out") / "benchmarks-quick"
    out_dir = Path(out_dir)
    ns = (2, 3) if quick else tuple(range(2, 11))
    runs, target = (3, 2e-4) if quick else (31, 1e-3)
    print(f"Fig. 3 again: planar chains n = {ns[0]}..{ns[-1]}, {runs} interleaved runs per figure")
    result = measure(ns, runs=runs, target=target)
    for note in result.skipped:
        print(f"  skipped: {note}")
    worst = ", ".join(f"{k} {v:.1e}" for k, v in result.max_error.items())
    print(f"  all tools agree with bare Pinocchio (largest relative deviation: {worst})")
    print()
    print(markdown_table(result))
    print()
    print(environment_line())
    png = plot(result, out_dir / "fig3.png", title_suffix=f"\n{environment_line()}")
    js = save_json(result, out_dir / "fig3.json")
    print(f"wrote {png} and {js}")
    return result
