"""``mcatune mcas``: the registered MCAs with their family, thesis section, whether they run online,
their parameter count and both kinds of preset, read from the registry (no simulation)."""

from __future__ import annotations

import argparse
from typing import Any

from service import formatting
from service.cli_common import dump_json


def mca_catalog() -> list[dict[str, Any]]:
    """One {name, family, thesis, causal, params, searched, presets, tuning_presets, description} per MCA.

    ``causal``: the MCA runs sample by sample on the ride as it comes (online, a stepper), or needs the
    whole ride ahead (ZyRo's optimal tracking); ``searched``: the parameters its ``default`` tuning
    preset searches."""
    from mcas.registry import MCAS
    from tuner.presets import default_preset, tuning_preset_names

    return [{"name": spec.name, "family": spec.family, "thesis": spec.thesis, "causal": spec.causal,
             "params": len(spec.schema()), "searched": default_preset(spec).space.dim,
             "presets": sorted(spec.presets()), "tuning_presets": tuning_preset_names(spec.name),
             "description": spec.description} for spec in MCAS.values()]


def cmd_mcas(args: argparse.Namespace) -> int:
    rows = mca_catalog()
    if args.json:
        print(dump_json(rows))
        return 0
    print(formatting.table(
        ("MCA", "family", "thesis", "runs", "params", "searched", "parameter presets", "tuning presets"),
        [(r["name"], r["family"], r["thesis"].split(",")[0], "online" if r["causal"] else "offline",
          r["params"], r["searched"], ",".join(r["presets"]), ",".join(r["tuning_presets"])) for r in rows]))
    print("\nonline: causal, runs sample by sample (a stepper); offline: needs the whole ride ahead. "
          "searched: the parameters the 'default' tuning preset searches. Names are case-insensitive.")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mcas", help="the MCAs: family, thesis section, online/offline, parameters, presets",
                       description="List the registered MCAs with their family, thesis section, whether they "
                                   "run online (causal), their parameter count and both kinds of preset. "
                                   "No simulation.")
    p.add_argument("--json", action="store_true", help="machine-readable output on stdout")
    p.set_defaults(func=cmd_mcas)
