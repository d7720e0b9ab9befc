"""Print the configuration reference (every field of the env and train configs: type, default, bound, meaning) as
Markdown on stdout; ``docs/config_reference.md`` is its output (`legged_gait.utils.config_doc`):

    python -m legged_gait.scripts.config_reference > docs/config_reference.md
"""

from __future__ import annotations

import argparse
import sys

from legged_gait.utils.config_doc import section_table, sections


def reference_markdown() -> str:
    """The whole page: the env config (``env.yaml``, ``--set env.<path>=...``) and the train config
    (``train.yaml``, ``--set <path>=...``), every field, with the registered tasks' values that differ."""
    from legged_gait.algo.config import TrainCfg
    from legged_gait.envs.config import EnvCfg
    from legged_gait.tasks import get_task, list_tasks

    names = [n for n in list_tasks() if not n.endswith("_play")]
    env_tasks = {n: get_task(n).env_cfg() for n in names}
    train_tasks = {n: get_task(n).train_cfg() for n in names}
    out = [
        "# Configuration reference",
        "",
        "<!-- generated: python -m legged_gait.scripts.config_reference > docs/config_reference.md; do not edit -->",
        "",
        "Every field of the two configs of a run, as written to its `env.yaml` and `train.yaml`: the type, the default "
        "(the dataclass's, the paper's values; below it the registered tasks' values where they differ: "
        f"{', '.join(f'`{n}`' for n in names)}), the bound the config checks (`legged_gait.utils.config`; every "
        "float must also be finite unless `inf allowed`) and the meaning, from the source's comments and docstrings. "
        "Change a field with `train.py --set env.<path>=<value>` (env) or `--set <path>=<value>` (train), e.g. "
        "`--set env.terrain.num_rows=5 algorithm.camp.batch_size=2048`; the `_play` tasks are the training tasks "
        "with randomization, noise and curricula off (`envs.config.play_variant`).",
        "",
        "## Env config (`env.yaml`, `--set env.<path>=...`)",
        "",
    ]
    for section in sections(EnvCfg(), "", env_tasks):
        out += section_table(section, "env")
    out += ["## Train config (`train.yaml`, `--set <path>=...`)", ""]
    for section in sections(TrainCfg(), "", train_tasks):
        out += section_table(section, "train")
    return "\n".join(out).rstrip("\n") + "\n"


def main(argv: list[str] | None = None) -> str:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    text = reference_markdown()
    sys.stdout.write(text)
    return text


def cli(argv: list[str] | None = None) -> int:
    main(argv)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
