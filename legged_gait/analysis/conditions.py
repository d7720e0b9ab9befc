"""The paper's test conditions and table layout: sizes and task parameters (`EvalSettings`), the table's columns
(actor x gait) and rows (terrain x task parameter) with their labels.

Plain data, no simulator: `legged_gait.analysis.protocol` runs these conditions, `legged_gait.analysis.tables` lays
their results out; both import it, and tables imports nothing of the protocol.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from legged_gait.gaits import GAIT_TABLE


@dataclass(frozen=True)
class Column:
    """A column of the ablation table: ``actor`` 0 = the evaluated checkpoint, 1 = the HRL checkpoint;
    ``gait`` None = adaptive (gait generator)."""

    name: str
    actor: int
    gait: str | None


#: one column per gait of the table (`legged_gait.gaits`), labelled as there
COMMON_COLUMNS: tuple[Column, ...] = tuple(Column(g.label, 0, g.name) for g in GAIT_TABLE)
ADAPTIVE_C = Column("Adaptive(C)", 0, None)
ADAPTIVE_H = Column("Adaptive(H)", 1, None)


def table_columns(with_hrl: bool) -> list[Column]:
    """Columns in the paper's order; Adaptive(H) only with an HRL checkpoint."""
    return [ADAPTIVE_C, *([ADAPTIVE_H] if with_hrl else []), *COMMON_COLUMNS]


MAX_RUNS = 100
"""Most runs per seed (and seeds) of an evaluation: 100 x 100 agile worlds per speed and column are already more
than a GPU holds in one env."""
MAX_DURATION_S = 3600.0
"""The longest rollout of a test [s]: an hour of policy steps."""


@dataclass
class EvalSettings:
    """Sizes and task parameters of the tests (defaults: the paper's; times in s, speeds in m/s)."""

    runs: int = 5
    seeds: int = 5
    seed: int = 0
    height_cmd: float = 0.3  # h_b^cmd [m] of the common gaits
    # agile
    agile_speeds: tuple[float, ...] = (1.0, 2.0, 3.0, 4.0)
    agile_freq: float = 4.0
    agile_duration_s: float = 10.0
    agile_transient_s: float = 2.0
    rough_amplitude: float = 0.03  # m
    rough_width: float = 10.0  # m
    # robust
    robust_speed: float = 0.4
    robust_freq: float = 2.0
    robust_duration_s: float = 20.0
    robust_distance: float = 4.0  # m
    stair_heights: tuple[float, ...] = (0.05, 0.10, 0.15, 0.20)  # m
    stair_width: float = 0.25  # m
    slope_degrees: tuple[float, ...] = (10.0, 20.0, 30.0, 40.0)
    track_width: float = 6.0  # m
    # sliding friction of the robust tests, set on both the track and the feet: the foot geoms have priority 1 in
    # go1.xml, so MuJoCo uses the foot's friction in every foot contact (0.8 unless set), not the track's. Standing
    # on a slope of theta needs mu >= tan(theta) = 0.84 at 40 deg, walking up it more; 1.0 keeps every test
    # feasible and lies inside the training range of the foot friction (DomainRandCfg.friction_range 0.4-1.25)
    robust_friction: float = 1.0
    # gait fidelity
    fidelity_freqs: tuple[float, ...] = (2.0, 3.0, 4.0)
    fidelity_speed: float = 0.5
    fidelity_duration_s: float = 5.0
    fidelity_transient_s: float = 1.0
    contact_threshold: float = 1.0  # N
    # smoke-test sizes (EvalSettings.quick(), evaluate.py --quick): the tables and results.json say so
    is_quick: bool = False

    @classmethod
    def quick(cls, **changes) -> EvalSettings:
        """CPU smoke sizes: one run, two seeds, sub-second agile and fidelity rollouts; every table row and column is
        kept and the tables are titled as quick. The robust test stays feasible: 0.8 m in 3 s at 0.4 m/s (1.2 m
        reachable, 1.5 x the distance; the stairs and slopes start 0.5 m ahead, so the robot has to climb onto the
        first step); the paper's 4 m in 20 s is 2.5 x."""
        base = cls(
            runs=1,
            seeds=2,
            agile_duration_s=0.6,
            agile_transient_s=0.2,
            robust_duration_s=3.0,
            robust_distance=0.8,
            fidelity_duration_s=0.8,
            fidelity_transient_s=0.2,
            is_quick=True,
        )
        return replace(base, **changes)

    def largest_condition(self, tests, num_columns: int) -> int:
        """Worlds of the largest batched env the selected ``tests`` build (agile: speeds x columns x seeds x runs;
        robust: columns x runs; fidelity: gaits x frequencies x runs), for the memory check."""
        sizes = {
            "agile": len(self.agile_speeds) * num_columns * self.seeds * self.runs,
            "robust": num_columns * self.runs,
            "fidelity": len(GAIT_TABLE) * len(self.fidelity_freqs) * self.runs,
        }
        return max([sizes[t] for t in tests if t in sizes] or [0])

    def quick_title(self) -> str:
        """The line that heads quick tables (empty for a full evaluation)."""
        if not self.is_quick:
            return ""
        return (
            f"**Quick evaluation (--quick: {self.runs} run(s), {self.seeds} seed(s), {self.agile_duration_s:g} s "
            f"agile, {self.robust_duration_s:g} s / {self.robust_distance:g} m robust, {self.fidelity_duration_s:g} s "
            "fidelity rollouts): smoke-test sizes, not the paper's protocol; not results to report**"
        )

    def validate(self) -> None:
        """Cross-field checks: sizes, and a robust test that can succeed at the commanded speed."""
        from legged_gait.utils.config import ConfigError

        for name in ("runs", "seeds"):
            if not 1 <= getattr(self, name) <= MAX_RUNS:
                raise ConfigError(f"{name}: {getattr(self, name)!r} is not allowed; must be in [1, {MAX_RUNS}]")
        for name in ("agile_duration_s", "robust_duration_s", "fidelity_duration_s", "robust_speed"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"{name}: {getattr(self, name)!r} is not allowed; must be > 0")
        for name in ("agile_duration_s", "robust_duration_s", "fidelity_duration_s"):
            if getattr(self, name) > MAX_DURATION_S:
                raise ConfigError(f"{name}: {getattr(self, name)!r} is not allowed; must be <= {MAX_DURATION_S:g}")
        reach = self.robust_speed * self.robust_duration_s
        if reach < self.robust_distance:
            raise ConfigError(
                f"robust_duration_s: {self.robust_duration_s:g} s is not allowed with robust_distance "
                f"{self.robust_distance:g} m at robust_speed {self.robust_speed:g} m/s (reaches {reach:g} m); "
                f"must be >= {self.robust_distance / self.robust_speed:g} s"
            )
        pairs = (("agile_transient_s", "agile_duration_s"), ("fidelity_transient_s", "fidelity_duration_s"))
        for short, total in pairs:
            value, limit = getattr(self, short), getattr(self, total)
            if not 0 <= value < limit:
                raise ConfigError(f"{short}: {value!r} is not allowed; must be in [0, {total} = {limit!r})")


# ---------------------------------------------------------------- row labels (paper's task parameters)


def agile_label(speed: float) -> str:
    return f"v_x^cmd = {speed:g} m/s"


def stairs_label(height: float) -> str:
    return f"h_stair = {height * 100:g} cm"


def slope_label(degrees: float) -> str:
    return f"theta_slope = {degrees:g} deg"


def agile_conditions(s: EvalSettings) -> list[tuple[str, str, float]]:
    """(terrain row name, track kind, track parameter)."""
    return [("Normal flat", "flat", 0.0), ("Rough flat", "rough", s.rough_amplitude)]


def robust_conditions(s: EvalSettings) -> list[tuple[str, str, float, str]]:
    """(terrain row name, track kind, parameter, row label)."""
    return [("Stairs", "stairs", h, stairs_label(h)) for h in s.stair_heights] + [
        ("Slopes", "slope", d, slope_label(d)) for d in s.slope_degrees
    ]
