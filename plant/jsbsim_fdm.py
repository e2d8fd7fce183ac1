"""Opening a JSBSim model for the bench: the surfaces handed to the bench, then trimmed.

**The model's control laws are bypassed**, so the bench's FCC is the only one. JSBSim runs a
model's flight-control system before its aerodynamics in every step, and the components of it
that write the surface positions would overwrite whatever the bench set. So the model is loaded
from a copy of its folder whose main XML is changed in one way: after each component whose
``<output>`` (or name) is a mapped surface property, a switch is inserted that passes the
model's own value through while ``hilbench/bypass`` is 0 and the bench's
``hilbench/position/<property>`` once it is 1; the component's own ``<output>`` is removed
(a component *named* after the property is renamed ``hilbench/model/<property>``). The trim
runs with the bypass off, through the model's own controls (JSBSim's trim moves the pilot's
elevator, aileron, rudder and throttle commands); then the trimmed positions are copied into
the bench's properties and the bypass turned on, which leaves the trimmed state unchanged.
For the shipped F-16 this is what is needed: its ``fcs/fbw-override`` switch takes out only
the pitch loop; roll (the aerodynamics read ``fcs/aileron-pos-rad`` from the roll-rate PID's
path) and yaw (a yaw-rate and lateral-g PID with no override) stay closed without it.

Nothing of JSBSim is imported until a model is opened.
"""

from __future__ import annotations

import shutil
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import msgspec

from plant.errors import AircraftConfigError
from plant.jsbsim_model import JsbsimSpec

if TYPE_CHECKING:
    import jsbsim

FT_M = 0.3048
"""Metres per foot."""
SLUG_KG = 14.593902937
"""Kilograms per slug."""
SLUG_FT2_KGM2 = SLUG_KG * FT_M * FT_M
"""kg m^2 per slug ft^2."""
LBF_N = 4.4482216152605
"""Newtons per pound-force."""
SLUG_FT3_KG_M3 = SLUG_KG / FT_M**3
"""kg/m^3 per slug/ft^3."""

BYPASS_PROPERTY = "hilbench/bypass"
"""0: the model's own FCS drives the mapped surfaces (the trim); 1: the bench does."""


def bench_position_property(model_property: str) -> str:
    """The property the bench writes for one mapped surface (model signs, rad)."""
    return f"hilbench/position/{model_property}"


class TrimmedModel(msgspec.Struct, frozen=True):
    """A JSBSim model trimmed at the file's condition with the bench driving its surfaces.

    ``trim_positions`` are the mapped properties' values at the trim (model signs, rad).
    """

    fdm: jsbsim.FGFDMExec
    spec: JsbsimSpec
    trim_positions: dict[str, float]


class _Collector:
    """Collects JSBSim's log records (for the trim's report in an error message)."""

    def __init__(self) -> None:
        self.lines: list[str] = []

    def make(self) -> Any:
        import jsbsim

        lines = self.lines

        class Logger(jsbsim.FGLogger):
            def __init__(self) -> None:
                super().__init__()
                self.parts: list[str] = []

            def set_level(self, level: Any) -> None:
                self.parts = []

            def message(self, message: str) -> None:
                self.parts.append(message)

            def file_location(self, filename: str, line: int) -> None:
                self.parts.append(f"{filename}:{line}: ")

            def format(self, log_format: Any) -> None:
                pass

            def flush(self) -> None:
                text = "".join(self.parts).strip()
                if text:
                    lines.append(text)
                self.parts = []

        return Logger()


@contextmanager
def _jsbsim_log() -> Iterator[_Collector]:
    """JSBSim's messages collected (not printed) while a model is opened, in this thread."""
    import jsbsim

    collector = _Collector()
    previous = jsbsim.get_logger()
    jsbsim.set_logger(collector.make())
    try:
        yield collector
    finally:
        jsbsim.set_logger(previous)


def model_folder(spec: JsbsimSpec) -> Path:
    """The folder holding the model's folder (the package's own for a shipped name)."""
    if spec.aircraft_dir is not None:
        return spec.aircraft_dir
    import jsbsim

    return Path(jsbsim.get_default_root_dir()) / "aircraft"


def shipped_models() -> list[str]:
    """The models shipped in the ``jsbsim`` package."""
    import jsbsim

    base = Path(jsbsim.get_default_root_dir()) / "aircraft"
    return sorted(p.name for p in base.iterdir() if (p / f"{p.name}.xml").is_file())


def open_trimmed(spec: JsbsimSpec, path: Path, dt_s: float) -> TrimmedModel:
    """Load the model (surfaces bypassed), set the file's properties and trim it.

    ``AircraftConfigError`` naming the key for an unknown model, an unknown or unwritten
    property, or a trim that fails (with JSBSim's trim report).
    """
    import jsbsim

    folder = model_folder(spec)
    xml = folder / spec.model / f"{spec.model}.xml"
    if not xml.is_file():
        shipped = ", ".join(shipped_models()) if spec.aircraft_dir is None else ""
        where = f" (shipped: {shipped})" if shipped else ""
        raise AircraftConfigError(path, "jsbsim.model", f"no JSBSim model {spec.model!r}{where}")
    with _jsbsim_log() as log, tempfile.TemporaryDirectory(prefix="hilbench-jsbsim-") as tmp:
        patched = _bypassed_copy(folder / spec.model, Path(tmp) / spec.model, spec)
        fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(tmp)
        try:
            loaded, failure = fdm.load_model(spec.model), ""
        except jsbsim.BaseError as error:
            loaded, failure = False, str(error)
        if not loaded:
            detail = "; ".join([failure, *log.lines[-3:]]).strip("; ") or "no message"
            raise AircraftConfigError(path, "jsbsim.model", f"JSBSim cannot load it: {detail}")
    manager = fdm.get_property_manager()
    for mapping in spec.surfaces:
        key = f"surfaces.{mapping.surface}.property"
        if not manager.hasNode(mapping.property):
            raise AircraftConfigError(
                path, key, f"unknown property {mapping.property!r} in model {spec.model!r}"
            )
        if mapping.property not in patched:
            raise AircraftConfigError(
                path,
                key,
                f"no component of {spec.model!r}'s <flight_control> writes {mapping.property!r}"
                " (the bench drives a surface where the model's own FCS writes its position)",
            )
    for prop, value in spec.settings.items():
        if not manager.hasNode(prop):
            raise AircraftConfigError(
                path, f'jsbsim.set."{prop}"', f"unknown property in model {spec.model!r}"
            )
        fdm[prop] = value
    fdm.set_dt(dt_s)
    _trim(fdm, spec, path)
    positions = {m.property: float(fdm[m.property]) for m in spec.surfaces}
    for prop, value in positions.items():
        fdm[bench_position_property(prop)] = value
    fdm[BYPASS_PROPERTY] = 1.0
    return TrimmedModel(fdm=fdm, spec=spec, trim_positions=positions)


def _trim(fdm: jsbsim.FGFDMExec, spec: JsbsimSpec, path: Path) -> None:
    """JSBSim's full trim (udot, vdot, wdot, pdot, qdot, rdot to zero) at the condition."""
    import jsbsim

    cond = spec.condition
    fdm["ic/h-sl-ft"] = cond.altitude_m / FT_M
    if cond.tas_m_s is not None:
        fdm["ic/vt-fps"] = cond.tas_m_s / FT_M
    elif cond.mach is not None:
        fdm["ic/mach"] = cond.mach
    fdm["ic/gamma-deg"] = 0.0
    fdm["ic/psi-true-deg"] = cond.heading_deg
    with _jsbsim_log() as log:
        fdm.run_ic()
        trim = jsbsim.FGTrim(fdm, jsbsim.TrimMode.FULL)
        if trim.do_trim():
            return
        trim.report()
    failed = [" ".join(line.split()) for line in log.lines if "Failed" in line]
    reason = "; ".join(failed) or "; ".join(log.lines) or "no report"
    raise AircraftConfigError(path, "condition", f"JSBSim's trim failed: {reason}")


def _bypassed_copy(source: Path, target: Path, spec: JsbsimSpec) -> set[str]:
    """Copy the model's folder (XML files only) with the mapped surfaces' writers bypassed
    in its main file; the properties that were found written (and so bypassed)."""
    shutil.copytree(
        source,
        target,
        ignore=lambda folder, names: [
            n for n in names if not (n.endswith(".xml") or (Path(folder) / n).is_dir())
        ],
    )
    main = target / f"{spec.model}.xml"
    tree = ET.parse(main)
    wanted = {m.property for m in spec.surfaces}
    found: set[str] = set()
    root = tree.getroot()
    for block in [*root.iter("flight_control"), *root.iter("system"), *root.iter("autopilot")]:
        for channel in block.iter("channel"):
            for component in list(channel):
                writes = _writes(component, wanted)
                for prop in writes:
                    channel.insert(list(channel).index(component) + 1, _switch(component, prop))
                if writes and not found:  # the bench's properties, declared once
                    _declare(block, sorted(wanted))
                found.update(writes)
    tree.write(main, encoding="utf-8", xml_declaration=True)
    return found


def _writes(component: ET.Element, wanted: set[str]) -> list[str]:
    """The wanted properties ``component`` writes, its own writing of them removed."""
    writes: list[str] = []
    for output in component.findall("output"):
        prop = (output.text or "").strip()
        if prop in wanted:
            component.remove(output)
            writes.append(prop)
    name = component.get("name", "").strip()
    if name in wanted:
        component.set("name", f"hilbench/model/{name}")
        writes.append(name)
    return writes


def _switch(component: ET.Element, prop: str) -> ET.Element:
    """The switch that writes ``prop``: the model's value, or the bench's when bypassed."""
    switch = ET.Element("switch", name=f"hilbench/bypass/{prop}")
    ET.SubElement(switch, "default", value=_component_property(component))
    test = ET.SubElement(switch, "test", value=bench_position_property(prop))
    test.text = f"{BYPASS_PROPERTY} == 1"
    ET.SubElement(switch, "output").text = prop
    return switch


def _component_property(component: ET.Element) -> str:
    """The property holding a component's value (JSBSim puts a bare name under ``fcs/``)."""
    name = component.get("name", "").strip()
    return name if "/" in name else "fcs/" + name.lower().replace(" ", "-")


def _declare(block: ET.Element, props: list[str]) -> None:
    """Declare the bypass and the bench's position properties (0) at the top of ``block``."""
    for prop in [BYPASS_PROPERTY, *(bench_position_property(p) for p in props)][::-1]:
        element = ET.Element("property", value="0")
        element.text = prop
        block.insert(0, element)
