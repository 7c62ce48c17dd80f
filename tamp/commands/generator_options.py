"""``--chain-fraction``, the generator option shared by ``tamp scene``, ``tamp bench`` and ``tamp train``."""

from __future__ import annotations

import argparse

from tamp.errors import TampInputError


def add_chain_fraction_argument(p: argparse.ArgumentParser, what: str) -> None:
    """Add ``--chain-fraction`` (default: the generator's calibrated value, resolved when the command runs)."""
    p.add_argument("--chain-fraction", type=float, default=None,
                   help=f"share of {what} drawn from the H chain's categories; 0 = uniform over the scene's "
                        "categories (default: the calibrated value, docs/scenes.md)")


def chain_fraction_of(args: argparse.Namespace) -> float:
    """The ``--chain-fraction`` value, or the generator's default; exit 2 outside [0, 1]."""
    if args.chain_fraction is None:
        from tamp.generator import DEFAULT_CHAIN_FRACTION

        return DEFAULT_CHAIN_FRACTION
    if not 0.0 <= args.chain_fraction <= 1.0:
        raise TampInputError(f"--chain-fraction {args.chain_fraction}: must be in [0, 1]")
    return float(args.chain_fraction)
