"""``hilbench dbc``: regenerate the per-lane DBC files from the CANaerospace ID map."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bench.paths import configs_dir
from links.can.idmap import ID_MAP_FILE_NAME, load_id_map

HELP = "regenerate the CAN DBC files from the CANaerospace ID map (--check: fail if stale)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options: the ID map to read and check-only mode."""
    parser.add_argument(
        "--id-map",
        type=Path,
        default=None,
        metavar="FILE",
        help=f"ID map TOML (default: configs/can/{ID_MAP_FILE_NAME}); DBCs are written beside it",
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="write nothing; exit 1 if a DBC file is missing or differs from the ID map",
    )


def run(args: argparse.Namespace) -> int:
    """Write (or with --check compare) one DBC per lane; 0 when up to date or written."""
    from links.can.dbc import stale_dbc_files, write_dbc_files  # cantools: only when used

    path: Path = args.id_map or configs_dir() / "can" / ID_MAP_FILE_NAME
    id_map = load_id_map(path)
    if args.check:
        stale = stale_dbc_files(id_map)
        for p in stale:
            print(f"stale: {p} (run `hilbench dbc` to regenerate)", file=sys.stderr)
        if not stale:
            print(f"up to date: DBC files of {path}")
        return 1 if stale else 0
    for p in write_dbc_files(id_map):
        print(f"wrote {p}")
    return 0
