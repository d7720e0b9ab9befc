"""Print the configuration reference (every field of the env and train configs: type, default, bound, meaning) as
Markdown on stdout; ``docs/config_reference.md`` is its output (`legged_gait.utils.config_doc`):

    python -m legged_gait.scripts.config_reference > docs/config_reference.md
"""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> str:
    argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter).parse_args(argv)
    from legged_gait.utils.config_doc import reference_markdown

    text = reference_markdown()
    sys.stdout.write(text)
    return text


def cli(argv: list[str] | None = None) -> int:
    main(argv)
    return 0


if __name__ == "__main__":
    sys.exit(cli())
