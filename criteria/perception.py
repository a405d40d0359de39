"""Perceived motion errors: vestibular models applied to target and simulated motion (appendix D).

The otolith (Tab. D.1, eq. D.1-D.3) takes the specific forces f_y, f_x, the semicircular canals
(Tab. D.2, eq. D.4-D.7) the angular velocities ω_x, ω_y; the MCAs' own models (Tab. B.1/B.2,
``mcas.blocks.vestibular``) can be chosen instead.  For each channel the target (the scaled
k·f_Vy, k·ω_Vx, …) and the simulated signal go through the same model, and

    perceived error ê = H(x_V) − H(x_S) = H(x_V − x_S)

is compared with the perception threshold δ of Tab. D.3: max |ê|/δ, RMS(ê)/δ and the share of
time with |ê| > δ — reported beside the same indices of the physical error e = x_V − x_S.

Named defaults (``PerceptionConfig``): Reid-Nahon otolith and canal (the sources of the
thresholds δ_O = 0.17 m/s² of Tab. 5.9); Reid-Nahon thresholds (Tab. D.3); every model is
normalised to unit gain where the organ transmits (DC for the otolith, mid-band for the canal),
so ê is in stimulus units and a sustained physical error of δ is perceived as δ; the continuous
models are discretised by the bilinear (Tustin) transform and run from rest.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from mcas.blocks.filters import DiscreteFilter
from mcas.errors import McatuneError
from mcas.motion import SimulatedMotion

if TYPE_CHECKING:  # python-control is imported where it is used: ~1 s a process that needs none
    import control

CHANNELS: Mapping[str, tuple[str, str, str]] = {
    "f_y": ("otolith", "f_Vy", "f_y"),
    "f_x": ("otolith", "f_Vx", "f_x"),
    "omega_x": ("canal", "omega_Vx", "omega_x"),
    "omega_y": ("canal", "omega_Vy", "omega_y"),
}
"""Channel → (organ, target attribute, simulated attribute) of ``SimulatedMotion``."""


class PerceptionError(McatuneError):
    """Bad perception input; the message names the field."""


@dataclass(frozen=True)
class OrganModel:
    """A linear organ model num(s)/den(s) of the stimulus (f or ω) with its transmitting gain."""

    name: str
    organ: str
    num: tuple[float, ...]
    den: tuple[float, ...]
    gain: float
    source: str = ""

    def __post_init__(self) -> None:
        if self.organ not in ("otolith", "canal"):
            raise PerceptionError(f"organ model {self.name!r}: organ must be 'otolith' or 'canal', "
                                  f"got {self.organ!r}")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise PerceptionError(f"organ model {self.name!r}: gain must be > 0, got {self.gain!r}")
        if len(np.trim_zeros(np.asarray(self.num, float), "f")) > len(self.den):
            raise PerceptionError(f"organ model {self.name!r}: num/den is improper")

    def transfer_function(self, normalise: bool = True) -> control.TransferFunction:
        k = 1.0 / self.gain if normalise else 1.0
        import control

        return control.tf(k * np.asarray(self.num, float), np.asarray(self.den, float))


def _poly(*factors: list[float]) -> np.ndarray:
    out = np.array([1.0])
    for f in factors:
        out = np.polymul(out, f)
    return out


@lru_cache(maxsize=1)
def _table() -> dict[str, Any]:
    text = resources.files("criteria").joinpath("data/perception_models.yaml").read_text(encoding="utf-8")
    return yaml.safe_load(text)


def _otolith_from_table(name: str, row: Mapping[str, Any]) -> OrganModel:
    K = float(row.get("K") or 1.0)
    lags = [[float(row[t]), 1.0] for t in ("T1", "T2") if row.get(t)]
    lead = [float(row["T_L"]), 1.0] if row.get("T_L") else [1.0]
    return OrganModel(name=name, organ="otolith", num=tuple(K * np.asarray(lead)), den=tuple(_poly(*lags)),
                      gain=K, source=f"Tab. D.1 ({name}, {row['model']}) {row.get('note') or ''}".strip())


def _canal_from_table(name: str, row: Mapping[str, Any], axis: str) -> OrganModel:
    K = float(row.get("K") or 1.0)
    tau1 = float((row.get("tau1_axes") or {}).get(axis, row["tau1"]))
    model = row["model"]
    tau2, tau_a, tau_L = (float(row.get(k) or 0.0) for k in ("tau2", "tau_a", "tau_L"))
    num = [K * tau1, 0.0]                                    # s·(K τ1 ...) for the ω input
    den = [[tau1, 1.0]]
    if model in ("H_Scc,1", "H_Scc,2", "H_Scc,3") and tau2 > 0:
        den.append([tau2, 1.0])
    if model in ("H_Scc,2", "H_Scc,3"):
        num = np.polymul(num, [tau_a, 0.0])
        den.append([tau_a, 1.0])
    if model == "H_Scc,3" and tau_L > 0:
        num = np.polymul(num, [tau_L, 1.0])
    if model == "H_Scc,4" and tau_L > 0:
        den.append([tau_L, 1.0])
    return OrganModel(name=name, organ="canal", num=tuple(np.asarray(num, float)), den=tuple(_poly(*den)),
                      gain=K, source=f"Tab. D.2 ({name}, {model}, tau1 = {tau1:g} s for {axis}, applied to "
                                     f"omega as s*H) {row.get('note') or ''}".strip())


def _from_mca(name: str, organ: str) -> OrganModel | None:
    from mcas.blocks.vestibular import vestibular_model

    try:
        vm = vestibular_model(name)
    except McatuneError:
        return None
    if organ == "otolith":
        o = vm.otolith
        return OrganModel(name=vm.name, organ="otolith", num=tuple(o.numerator), den=tuple(o.denominator),
                          gain=o.dc_gain, source=f"{o.source} (MCA model, eq. 4.25/4.38)")
    c = vm.canal
    return OrganModel(name=vm.name, organ="canal", num=tuple(c.numerator), den=tuple(c.denominator),
                      gain=c.midband_gain,
                      source=f"{c.source} (MCA model, eq. 4.24/4.37)")


def organ_model(name: str | OrganModel, organ: str, axis: str = "omega_x") -> OrganModel:
    """An otolith/canal model by name: Tab. D.1/D.2 sources, else the MCAs' models (Tab. B.1/B.2)."""
    if isinstance(name, OrganModel):
        if name.organ != organ:
            raise PerceptionError(f"model {name.name!r} is a {name.organ} model", field=f"{organ}")
        return name
    rows = _table()[organ]
    for key, row in rows.items():
        if key.lower() == str(name).lower():
            return _otolith_from_table(key, row) if organ == "otolith" else _canal_from_table(key, row, axis)
    found = _from_mca(str(name), organ)
    if found is None:
        raise PerceptionError(f"unknown model {name!r}; known: {', '.join(rows)} (Tab. D.1/D.2) "
                              "or an MCA vestibular model (OpS, OpRN, Telban, Young-Meiry, OpTNon)",
     field=f"{organ}")
    return found


@dataclass(frozen=True)
class PerceptionThresholds:
    """Perception thresholds per channel (m/s² for f, rad/s for ω), Tab. D.3."""

    f_x: float = 0.17
    f_y: float = 0.17
    omega_x: float = float(np.deg2rad(3.0))
    omega_y: float = float(np.deg2rad(3.6))
    source: str = "Tab. D.3, Reid and Nahon (1985), rotations read as deg/s"

    def __post_init__(self) -> None:
        for ch in CHANNELS:
            v = getattr(self, ch)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise PerceptionError(f"must be a positive number, got {v!r}", field=f"thresholds.{ch}")

    @classmethod
    def from_table(cls, name: str) -> PerceptionThresholds:
        rows = _table()["thresholds"]
        for key, row in rows.items():
            if key.lower() == str(name).lower():
                return cls(f_x=float(row["f_x"]), f_y=float(row["f_y"]),
                           omega_x=float(np.deg2rad(row["omega_x_deg_s"])),
                           omega_y=float(np.deg2rad(row["omega_y_deg_s"])),
                           source=f"Tab. D.3, {key}: {row.get('note', '')}; rotations read as deg/s")
        raise PerceptionError(f"unknown source {name!r}; known: {', '.join(rows)}", field="thresholds")


@dataclass(frozen=True)
class PerceptionConfig:
    """Which models, thresholds and channels (all named, overridable defaults)."""

    otolith: str | OrganModel = "Reid-Nahon"
    canal: str | OrganModel = "Reid-Nahon"
    thresholds: PerceptionThresholds = field(default_factory=PerceptionThresholds)
    channels: tuple[str, ...] = tuple(CHANNELS)
    normalise_gain: bool = True
    discretisation: str = "bilinear"

    def __post_init__(self) -> None:
        unknown = [c for c in self.channels if c not in CHANNELS]
        if unknown or not self.channels:
            raise PerceptionError(f"unknown {unknown}; known: {', '.join(CHANNELS)}", field="channels")

    @property
    def assumptions(self) -> tuple[str, ...]:
        oto, scc = (m.name if isinstance(m, OrganModel) else m for m in (self.otolith, self.canal))
        out = [f"perception: otolith model {oto!r}, canal model {scc!r} "
               "(appendix D), thresholds " + self.thresholds.source,
               f"perception: continuous models discretised by '{self.discretisation}' and run from rest; "
               "perceived error = H(target) - H(simulated)"]
        if self.normalise_gain:
            out.append("perception: models normalised to unit DC gain (otolith) / unit mid-band gain "
                       "(canal), so perceived errors are in stimulus units comparable with the thresholds")
        return tuple(out)


@dataclass(frozen=True)
class ChannelPerception:
    """Physical and perceived error indices of one channel, in threshold units."""

    channel: str
    organ: str
    model: str
    threshold: float
    perceived_max: float
    perceived_rms: float
    perceived_share_above: float
    physical_max: float
    physical_rms: float
    physical_share_above: float
    perceived_target: np.ndarray = field(repr=False)
    perceived_simulated: np.ndarray = field(repr=False)

    def as_dict(self, series: bool = False) -> dict[str, Any]:
        d = {k: v for k, v in dataclasses.asdict(self).items()
             if k not in ("perceived_target", "perceived_simulated")}
        if series:
            d["perceived_target"] = self.perceived_target.tolist()
            d["perceived_simulated"] = self.perceived_simulated.tolist()
        return d


@dataclass(frozen=True)
class PerceptionReport:
    """Perceived-error indices of one ride beside the physical ones."""

    channels: tuple[ChannelPerception, ...]
    assumptions: tuple[str, ...]

    def channel(self, name: str) -> ChannelPerception:
        for c in self.channels:
            if c.channel == name:
                return c
        raise PerceptionError(f"{name!r} not in this report ({[c.channel for c in self.channels]})",
                              field="channel")

    def as_dict(self, series: bool = False) -> dict[str, Any]:
        return {"channels": {c.channel: c.as_dict(series) for c in self.channels},
                "max_perceived_error": max((c.perceived_max for c in self.channels), default=0.0),
                "assumptions": list(self.assumptions)}


def perceive(signal: np.ndarray, model: OrganModel, Ts: float, *, normalise: bool = True,
             method: str = "bilinear") -> np.ndarray:
    """The model's response to ``signal`` from rest (discretised at Ts, ``scipy.signal.lfilter``)."""
    tf = model.transfer_function(normalise)
    x = np.asarray(signal, dtype=float)
    if len(model.den) == 1:                                  # static gain
        return float(tf.num[0][0][-1] / tf.den[0][0][-1]) * x
    return DiscreteFilter.from_tf(tf, Ts, method=method).run(x)


def _indices(e: np.ndarray, delta: float) -> tuple[float, float, float]:
    a = np.abs(e) / delta
    return float(a.max()), float(np.sqrt(np.mean(a**2))), float(np.mean(a > 1.0))


def perceived_errors(motion: SimulatedMotion, config: PerceptionConfig | None = None) -> PerceptionReport:
    """Apply the organ models to target and simulated motion; indices per channel (see module doc)."""
    cfg = PerceptionConfig() if config is None else config
    Ts = motion.Ts
    if not (np.isfinite(Ts) and Ts > 0):
        raise PerceptionError(f"needs a uniform increasing time grid, got Ts = {Ts!r}", field="motion.t")
    out = []
    for ch in cfg.channels:
        organ, target_attr, sim_attr = CHANNELS[ch]
        model = organ_model(cfg.otolith if organ == "otolith" else cfg.canal, organ, axis=ch)
        x_V = np.asarray(getattr(motion, target_attr), dtype=float)
        x_S = np.asarray(getattr(motion, sim_attr), dtype=float)
        for attr, x in ((target_attr, x_V), (sim_attr, x_S)):
            if x.shape != motion.t.shape:
                raise PerceptionError(f"expected {motion.t.size} samples, got shape {x.shape}",
                                      field=f"motion.{attr}")
            bad = np.nonzero(~np.isfinite(x))[0]
            if bad.size:
                raise PerceptionError(f"row {int(bad[0])} is not finite", field=f"motion.{attr}")
        p_V = perceive(x_V, model, Ts, normalise=cfg.normalise_gain, method=cfg.discretisation)
        p_S = perceive(x_S, model, Ts, normalise=cfg.normalise_gain, method=cfg.discretisation)
        delta = float(getattr(cfg.thresholds, ch))
        pm, pr, ps = _indices(p_V - p_S, delta)
        qm, qr, qs = _indices(x_V - x_S, delta)
        out.append(ChannelPerception(channel=ch, organ=organ, model=model.name, threshold=delta,
                                     perceived_max=pm, perceived_rms=pr, perceived_share_above=ps,
                                     physical_max=qm, physical_rms=qr, physical_share_above=qs,
                                     perceived_target=p_V, perceived_simulated=p_S))
    return PerceptionReport(channels=tuple(out), assumptions=cfg.assumptions)
