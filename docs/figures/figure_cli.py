"""The command line the figure scripts of docs/figures/ share: ``--out`` (checked before any
work starts, never overwritten without ``--force``) and the script's own options."""
from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path


def figure_command(doc: str, default_out: Path, add_options: Callable[[argparse.ArgumentParser], None],
                   draw: Callable[[argparse.Namespace], Path], argv=None) -> int:
    parser = argparse.ArgumentParser(description=" ".join(doc.split("\n\n")[0].split()),
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--out", type=Path, default=default_out, help="the figure (PNG)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --out")
    add_options(parser)
    args = parser.parse_args(argv)
    if args.out.exists() and not args.force:
        parser.error(f"{args.out} exists; pass --force to overwrite it")
    if not args.out.parent.is_dir():
        parser.error(f"{args.out.parent} is not a folder")
    print(f"wrote {draw(args)}")
    return 0
