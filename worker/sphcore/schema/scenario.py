"""The scenario: the user's contract with sphlab (pydantic v2 only; never imports numba).

A scenario describes one simulation.  Every physics choice is a *slot* with a discriminated union
(``kind``): EOS, strength, fracture, artificial viscosity, artificial stress, XSPH, gravity.  A slot
left at ``{"kind": "none"}`` is absent from the compiled loop (see :mod:`sphcore.schema.plan`).

All quantities are SI: metres, seconds, kilograms, pascals, joules per kilogram.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, Field, TypeAdapter, ValidationError, model_validator
from pydantic_core import InitErrorDetails

from ..fields import SELECTABLE as SELECTABLE_FIELDS
from ..physics.artificial_stress import ARTIFICIAL_STRESS_MODELS
from ..physics.eos import EOS_MODELS
from ..physics.fracture import FRACTURE_MODELS
from ..physics.strength import STRENGTH_MODELS
from ..physics.viscosity import VISCOSITY_MODELS
from ..physics.xsph import XSPH_MODELS
from .materials import LIBRARY, preset
from ..physics.params import Coord, Density, Length, SpecificEnergy, Speed, Strict, Stress, Vector, Velocity

# ---------------------------------------------------------------------------------------------
# EOS slot: one model per module of sphcore.physics.eos, the union built from its registry
EOS = Annotated[Union[tuple(m.Params for m in EOS_MODELS.values())], Field(discriminator="kind")]


# ---------------------------------------------------------------------------------------------
# strength slot: one model per module of sphcore.physics.strength, the union built from its registry
Strength = Annotated[Union[tuple(m.Params for m in STRENGTH_MODELS.values())], Field(discriminator="kind")]


# ---------------------------------------------------------------------------------------------
# fracture slot: one model per module of sphcore.physics.fracture
Fracture = Annotated[Union[tuple(m.Params for m in FRACTURE_MODELS.values())], Field(discriminator="kind")]


# ---------------------------------------------------------------------------------------------
def merge_overrides(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """Deep-merge ``over`` into ``base``; a slot whose ``kind`` changes is replaced whole."""
    out = dict(base)
    for key, value in over.items():
        old = out.get(key)
        if isinstance(value, dict) and isinstance(old, dict) and value.get("kind", old.get("kind")) == old.get("kind"):
            out[key] = merge_overrides(old, value)
        else:
            out[key] = value
    return out


class Material(Strict):
    """A material: a library ``preset`` plus overrides, or a full description."""

    preset: str | None = Field(None, description=f"library material: one of {sorted(LIBRARY)}")
    description: str = Field("", max_length=500)
    density: Density = Field(description="reference (initial) density rho0 [kg/m^3]")
    eos: EOS
    strength: Strength = Field(default_factory=STRENGTH_MODELS["none"].Params)
    fracture: Fracture = Field(default_factory=FRACTURE_MODELS["none"].Params)

    @model_validator(mode="before")
    @classmethod
    def _apply_preset(cls, data: Any) -> Any:
        if isinstance(data, dict) and data.get("preset") is not None:
            name = data["preset"]
            if not isinstance(name, str) or name not in LIBRARY:
                raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(LIBRARY))}")
            base = preset(name)
            eos_over = data.get("eos") if isinstance(data.get("eos"), dict) else {}
            if "density" in data and "rho0" in base["eos"] and "rho0" not in eos_over:
                base["eos"]["rho0"] = data["density"]  # a density override moves the EOS reference state
            data = merge_overrides(base, data)
        return data

    @model_validator(mode="after")
    def _consistent(self) -> "Material":
        if hasattr(self.eos, "rho0") and self.eos.rho0 is None:
            self.eos.rho0 = self.density
        if self.strength.kind != "none" and self.eos.kind == "ideal_gas":
            raise ValueError("strength: an ideal gas cannot carry deviatoric stress; use a solid EOS")
        if self.fracture.kind != "none" and self.strength.kind == "none":
            raise ValueError("fracture: Grady-Kipp damage needs a strength model (any kind but none)")
        return self

    def bulk_modulus(self) -> float:
        """Reference bulk modulus K [Pa] (for wave speeds and time steps)."""
        e = self.eos
        if e.kind in ("linear", "murnaghan"):
            return e.bulk_modulus
        if e.kind == "tillotson":
            return e.A
        if e.kind == "stiffened_gas":
            return e.gamma * e.p_inf
        return 0.0

    def shear_modulus(self) -> float:
        return getattr(self.strength, "shear_modulus", 0.0)

    def longitudinal_wave_speed(self) -> float:
        """c_L = sqrt((K + 4 mu / 3) / rho0) [m/s]."""
        return math.sqrt((self.bulk_modulus() + 4.0 * self.shear_modulus() / 3.0) / self.density)


# ---------------------------------------------------------------------------------------------
# geometry
class Box(Strict):
    kind: Literal["box"] = "box"
    min: Vector = Field(description="lower corner [m]")
    max: Vector = Field(description="upper corner [m]")


class Sphere(Strict):
    """A sphere in 3D, a disc in 2D, a segment in 1D."""

    kind: Literal["sphere"] = "sphere"
    center: Vector = Field(description="centre [m]")
    radius: Length = Field(description="radius [m]")


class Cylinder(Strict):
    """A solid cylinder (3D only)."""

    kind: Literal["cylinder"] = "cylinder"
    center: Vector = Field(description="centre of the axis segment [m]")
    radius: Length = Field(description="radius [m]")
    length: Length = Field(description="length along the axis [m]")
    axis: Literal["x", "y", "z"] = Field("z", description="axis direction")


class Ring(Strict):
    """An annulus in 2D; a cylindrical shell of ``length`` along z in 3D."""

    kind: Literal["ring"] = "ring"
    center: Vector = Field(description="centre [m]")
    inner_radius: Length = Field(description="inner radius [m]")
    outer_radius: Length = Field(description="outer radius [m]")
    length: Length | None = Field(None, description="axial length in 3D [m]")

    @model_validator(mode="after")
    def _radii(self) -> "Ring":
        if not self.inner_radius < self.outer_radius:
            raise ValueError("inner_radius must be smaller than outer_radius")
        return self


Shape = Annotated[Union[Box, Sphere, Cylinder, Ring], Field(discriminator="kind")]


class CantileverMode(Strict):
    """Initial transverse velocity of the first bending mode of a clamped plate (Gray et al. 2001).

    v_y(x) = v_tip [M (cos kx - cosh kx) - N (sin kx - sinh kx)] / Q with x measured from the clamp,
    k L = 1.87510, M = sin kL + sinh kL, N = cos kL + cosh kL, Q = 2 (cos kL sinh kL - sin kL cosh kL).
    """

    kind: Literal["cantilever_first_mode"] = "cantilever_first_mode"
    clamp_x: Coord = Field(description="x of the clamped end [m]")
    length: Length = Field(description="free length L [m]")
    tip_velocity: Speed = Field(description="transverse velocity at x = L [m/s]")


class RadialVelocity(Strict):
    """Added radial initial velocity v = speed (x - c)/|x - c| (speed < 0: inward, e.g. the Noh implosion)."""

    kind: Literal["radial"] = "radial"
    speed: Speed = Field(description="radial speed [m/s]; negative points towards the centre")
    center: Vector | None = Field(None, description="centre of the field [m]; default: the shape's centre")


class Body(Strict):
    """A body: a shape filled with particles on a cubic lattice of spacing ``dx``."""

    name: str = Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_.\- ]+$")
    material: str = Field(description="key into the scenario's materials")
    shape: Shape
    velocity: Velocity | None = Field(None, description="initial velocity [m/s], one entry per dimension")
    angular_velocity: list[Annotated[float, Field(ge=-1e9, le=1e9)]] | None = Field(
        None, description="angular velocity about the shape centre [rad/s]: [w_z] in 2D, [wx, wy, wz] in 3D"
    )
    velocity_gradient: list[list[Annotated[float, Field(ge=-1e9, le=1e9)]]] | None = Field(
        None, description="added affine initial velocity G (x - centre) [1/s], dim x dim (e.g. a uniform stretch)"
    )
    velocity_mode: CantileverMode | None = Field(None, description="added initial velocity field (2D/3D)")
    velocity_field: RadialVelocity | None = Field(
        None, description="added radial initial velocity field (a particle exactly at the centre gets none)"
    )
    internal_energy: SpecificEnergy | None = Field(None, description="initial specific internal energy [J/kg]")
    pressure: float | None = Field(None, ge=-1e13, le=1e13, description="initial pressure [Pa] (gases: sets e)")
    initial_deviatoric_stress: list[list[Stress]] | None = Field(
        None, description="uniform initial deviatoric stress S [Pa], dim x dim, symmetric (trace-free in 3D)"
    )
    motion: Literal["free", "kinematic"] = Field(
        "free",
        description="free: integrated; kinematic: velocity held at v0 + w x (x - centre) (clamped or pulled particle sets)",
    )
    flaws: bool = Field(True, description="deal Weibull flaws to this body if its material fractures")
    lattice: Literal["cells", "nodes"] = Field(
        "cells",
        description="cells: points at the centres of dx cubes (aligned with the shape's centre or lower corner); "
        "nodes: points on a grid through the shape's centre (PySPH's mgrid convention)",
    )
    initial_damage: float | None = Field(
        None, ge=0.0, le=1.0,
        description="initial scalar damage D in [0, 1] (fracture materials only); D = 1 is a cohesionless granular "
        "fluid: it keeps compression but no tension or shear. The solver stores D^(1/dim) and marks "
        "ceil(D n_flaws) flaws active, so the damage cap keeps D",
    )
    dx: Length | None = Field(None, description="lattice spacing [m]; default resolution.dx")


# ---------------------------------------------------------------------------------------------
# physics options
# the slots of sphcore.physics: each union built from its registry
Viscosity = Annotated[Union[tuple(m.Params for m in VISCOSITY_MODELS.values())], Field(discriminator="kind")]
ArtificialStress = Annotated[Union[tuple(m.Params for m in ARTIFICIAL_STRESS_MODELS.values())], Field(discriminator="kind")]
XSPHModel = Annotated[Union[tuple(m.Params for m in XSPH_MODELS.values())], Field(discriminator="kind")]


class NoGravity(Strict):
    kind: Literal["none"] = "none"


class UniformGravity(Strict):
    kind: Literal["uniform"] = "uniform"
    g: Velocity = Field(description="acceleration [m/s^2], one entry per dimension")


class Physics(Strict):
    """Physics switches that are not material properties."""

    artificial_viscosity: Viscosity = Field(default_factory=VISCOSITY_MODELS["monaghan"].Params)
    artificial_stress: ArtificialStress = Field(default_factory=ARTIFICIAL_STRESS_MODELS["none"].Params)
    xsph: XSPHModel = Field(default_factory=XSPH_MODELS["none"].Params)
    gravity: Annotated[Union[NoGravity, UniformGravity], Field(discriminator="kind")] = Field(default_factory=NoGravity)
    density: Literal["continuity", "summation"] = Field(
        "continuity", description="continuity (rate form) or kernel summation (fluids only)"
    )
    velocity_gradient_correction: bool = Field(
        False, description="linear-exact velocity gradient for the stress rate (Randles & Libersky 1996)"
    )
    kernel_gradient_correction: bool = Field(
        False,
        description="corrected kernel gradients M_i^-1 grad W in the stress divergence (Bonet & Lok 1999): "
        "linear-exact stress forces at free surfaces, momentum and energy still conserved (solids only)",
    )
    correction_order: Literal[1, 2] = Field(
        1,
        description="polynomial order the corrected gradients reproduce exactly [-]: 1 (Bonet & Lok 1999) or 2 "
        "(gradient solved together with the Hessian, removing the O(h) free-surface bias that softens bending; "
        "needs kernel_gradient_correction). Experimental: it needs Monaghan's artificial stress on all pairs against "
        "the tensile instability, and with it the Gray plate at dx = 2 mm is +6.0 % long, against +4.1 % for order 1 "
        "with the artificial stress on closer pairs (docs/validation.md, docs/physics.md section 4)",
    )


#: kernel support radius in units of h (sphcore.kernels.KERNELS, without importing numba)
KERNEL_SUPPORT = {"cubic_spline": 2.0, "wendland_c2": 2.0, "wendland_c4": 2.0, "quintic_spline": 3.0}


class Resolution(Strict):
    dx: Length = Field(description="default lattice spacing [m]")
    h_over_dx: float = Field(1.3, ge=0.8, le=3.0, description="smoothing length h / dx [-]")
    kernel: Literal["cubic_spline", "wendland_c2", "wendland_c4", "quintic_spline"] = "cubic_spline"
    variable_h: bool = Field(False, description="evolve h with dh/dt = (h/dim) div v (Benz 1990)")


class Integrator(Strict):
    scheme: Literal["predictor_corrector", "rk2_midpoint", "leapfrog"] = Field(
        "predictor_corrector",
        description="second-order scheme, two right-hand sides per step: predictor_corrector (Heun), rk2_midpoint, "
        "or leapfrog (kick-drift-kick; density, energy and stress drifted with the half-step velocity). Leapfrog "
        "keeps undamped elastic oscillations bounded for omega dt < 2, so elastic scenes can run with little or "
        "no artificial viscosity; Heun lets them grow slowly (docs/physics.md section 8)",
    )
    courant: float = Field(0.3, gt=0.0, le=1.0, description="dt <= C h / (c_L + ...) [-]")
    force_factor: float = Field(0.25, gt=0.0, le=1.0, description="dt <= f sqrt(h/|a|) [-]")
    damage_factor: float = Field(0.1, gt=0.0, le=1.0, description="max change of D^(1/dim) per step [-]")
    dt_max: float | None = Field(None, gt=0.0, le=1e6, description="upper bound on dt [s]")
    fixed_dt: float | None = Field(None, gt=0.0, le=1e6, description="constant dt [s] (overrides the criteria)")


class Time(Strict):
    t_end: float = Field(gt=0.0, le=1e9, description="end time [s]")
    max_steps: int = Field(1_000_000, ge=1, le=100_000_000, description="step cap [-]")


class Wall(Strict):
    """A rigid, frictionless plane: particles may not cross it."""

    point: Vector = Field(description="a point on the plane [m]")
    normal: Vector = Field(description="normal pointing into the domain [-]")


class Boundaries(Strict):
    walls: list[Wall] = Field(default_factory=list, max_length=6)
    periodic_x: tuple[Coord, Coord] | None = Field(None, description="periodic domain [x_min, x_max) along x [m]")
    periodic_y: tuple[Coord, Coord] | None = Field(None, description="periodic domain [y_min, y_max) along y (2D, 3D) [m]")
    periodic_z: tuple[Coord, Coord] | None = Field(None, description="periodic domain [z_min, z_max) along z (3D) [m]")

    def periodic_domain(self) -> dict[int, tuple[float, float]]:
        """Axis (0 = x) -> (min, max) of each periodic axis."""
        spans = (self.periodic_x, self.periodic_y, self.periodic_z)
        return {a: (float(v[0]), float(v[1])) for a, v in enumerate(spans) if v is not None}

    def periodic_axes(self) -> tuple[int, ...]:
        return tuple(self.periodic_domain())


class Output(Strict):
    snapshot_interval: float = Field(gt=0.0, le=1e9, description="simulated time between snapshots [s]")
    fields: list[Literal[SELECTABLE_FIELDS]] | None = Field(  # type: ignore[valid-type]
        None, description="fields per snapshot; default: all the scene has (the restart state is written whatever "
        "this selects)")
    precision: Literal["float64", "float32"] = Field("float64", description="float64 allows restarts")
    fragments: bool = Field(True, description="fragment analysis after each snapshot (fracture scenes)")
    fragment_linking_length: float = Field(
        1.0, gt=0.0, le=10.0,
        description="friends-of-friends linking length for fragments, in units of the smoothing length h [-]",
    )


class Guards(Strict):
    """Run-time checks; on a trip the run stops (or warns) with a diagnostic."""

    on_trip: Literal["stop", "warn"] = "stop"
    dt_min_fraction: float = Field(1e-4, gt=0.0, lt=1.0, description="trip when dt < fraction * dt0 [-]")
    max_energy_error: float = Field(0.5, gt=0.0, le=1e6, description="trip when |E - E0|/E0 exceeds this [-]")
    domain_scale: float = Field(100.0, ge=1.0, le=1e6, description="trip when a particle leaves the initial bounding box scaled by this [-]")
    min_neighbours: int = Field(0, ge=0, le=1000, description="trip when a particle has fewer neighbours [-]")
    max_neighbours: int = Field(2000, ge=1, le=100000, description="trip when a particle has more neighbours [-]")


class Deposit(Strict):
    """Energy added at t = 0 to the particles inside a sphere (disc in 2D, segment in 1D), e.g. a Sedov blast.

    Each particle inside gets a specific energy on top of its initial one (uniform, or weighted by a cubic
    spline of r/radius); the deposited total is exactly ``energy``.
    """

    center: Vector = Field(description="centre [m]")
    radius: Length = Field(description="radius [m]; must contain at least one particle")
    energy: float = Field(gt=0.0, le=1e25, description="total energy deposited [J] (per unit length in 2D, per unit area in 1D)")
    profile: Literal["uniform", "kernel"] = Field(
        "uniform",
        description="uniform: the same specific energy E/M_inside in every particle inside; kernel: specific energy "
        "proportional to the cubic spline W(r/radius) (support = radius), a smooth blast without a hot/cold jump",
    )


class Scenario(Strict):
    """One simulation."""

    name: str = Field("scenario", min_length=1, max_length=100)
    description: str = Field("", max_length=5000)
    dim: Literal[1, 2, 3] = Field(description="number of spatial dimensions")
    materials: dict[str, Material] = Field(min_length=1, max_length=16)
    bodies: list[Body] = Field(min_length=1, max_length=64)
    physics: Physics = Field(default_factory=Physics)
    resolution: Resolution
    integrator: Integrator = Field(default_factory=Integrator)
    time: Time
    boundaries: Boundaries = Field(default_factory=Boundaries)
    output: Output
    guards: Guards = Field(default_factory=Guards)
    deposits: list[Deposit] = Field(default_factory=list, max_length=16, description="energy deposits at t = 0")
    seed: int = Field(12345, ge=0, le=2**63 - 1, description="random seed (flaws, perturbations)")
    reference: Literal["none", "sod_shock_tube", "elastic_wave", "cantilever_period", "hugoniot_elastic_limit",
                       "taylor_bar_length"] = Field(
        "none", description="analytic or measured reference this scene is checked against (error reported with every run)"
    )

    @model_validator(mode="after")
    def _cross_field(self) -> "Scenario":
        problems = cross_field_problems(_Parts.of(self))
        if problems:
            raise ValidationError.from_exception_data("Scenario", [
                InitErrorDetails(type="value_error", loc=loc, input=_value_at(self, loc), ctx={"error": msg})
                for loc, msg in problems
            ])
        return self


# ---------------------------------------------------------------------------------------------
# cross-field rules: every independent problem at once, each as (loc, message naming that loc)
Loc = tuple[Union[str, int], ...]
Problem = tuple[Loc, str]


@dataclass
class _Parts:
    """A scenario's top-level fields as validated values; None where a field is missing or invalid.

    ``bodies`` holds None for a body that is invalid itself, ``materials`` the materials that are valid,
    ``material_names`` every name the scenario defines (None: it has no materials mapping at all).
    """

    dim: int | None
    materials: dict[str, Material]
    material_names: set[str] | None
    bodies: list[Body | None] | None
    physics: Physics | None
    resolution: Resolution | None
    integrator: Integrator | None
    time: Time | None
    boundaries: Boundaries | None
    output: Output | None
    guards: Guards | None
    deposits: list[Deposit] | None

    @classmethod
    def of(cls, sc: "Scenario") -> "_Parts":
        return cls(sc.dim, sc.materials, set(sc.materials), list(sc.bodies), sc.physics, sc.resolution,
                   sc.integrator, sc.time, sc.boundaries, sc.output, sc.guards, sc.deposits)

    @classmethod
    def of_raw(cls, raw: dict) -> "_Parts":
        """The fields of a scenario that failed validation, each validated on its own (bodies and materials
        one by one), so that the rules between the valid ones can still be checked."""
        v = {name: _field_value(name, raw) for name in Scenario.model_fields}
        names = None
        if isinstance(raw.get("materials"), dict):
            names = {k for k in raw["materials"] if isinstance(k, str)}
            if v["materials"] is None:
                v["materials"] = {k: m for k in names if (m := _valid(Material, raw["materials"][k])) is not None}
        if v["bodies"] is None and isinstance(raw.get("bodies"), list):
            v["bodies"] = [_valid(Body, b) for b in raw["bodies"]]
        return cls(v["dim"], v["materials"] or {}, names, v["bodies"], v["physics"], v["resolution"],
                   v["integrator"], v["time"], v["boundaries"], v["output"], v["guards"], v["deposits"])


_ADAPTERS: dict[str, TypeAdapter] = {}


def _valid(model: type[BaseModel], data: Any) -> Any:
    try:
        return model.model_validate(data)
    except ValidationError:
        return None


def _field_value(name: str, raw: dict) -> Any:
    """One top-level field of a scenario, validated on its own (its default when absent); None if invalid."""
    f = Scenario.model_fields[name]
    if name not in raw:
        return None if f.is_required() else f.get_default(call_default_factory=True)
    if name not in _ADAPTERS:
        _ADAPTERS[name] = TypeAdapter(Annotated[f.annotation, f])
    try:
        return _ADAPTERS[name].validate_python(raw[name])
    except ValidationError:
        return None


def _value_at(obj: Any, loc: Loc) -> Any:
    for p in loc:
        try:
            obj = obj[p] if isinstance(p, int) or isinstance(obj, dict) else getattr(obj, p)
        except (AttributeError, IndexError, KeyError, TypeError):
            return None
    return obj


def partial_problems(raw: Any) -> list[Problem]:
    """The cross-field problems among the fields of ``raw`` that are valid on their own (a scenario with field
    errors never reaches :meth:`Scenario._cross_field`)."""
    return cross_field_problems(_Parts.of_raw(raw)) if isinstance(raw, dict) else []


def cross_field_problems(p: _Parts) -> list[Problem]:
    """Every rule between fields that ``p`` breaks, each as (loc, message).  A rule is checked only when the
    fields it reads are valid and the rules it builds on pass (a body's material must resolve before the
    material's properties are checked against the body, a box must fit ``dim`` before its corners are
    compared), so that one mistake gives one error."""
    out: list[Problem] = []

    def bad(loc: Loc, msg: str) -> None:
        out.append((loc, msg))

    d = p.dim
    for i, b in enumerate(p.bodies or []):
        if b is None:
            continue
        where, at = f"bodies[{i}]", ("bodies", i)
        mat = None  # the body's material, once it resolves to a valid one
        if p.material_names is not None:
            if b.material not in p.material_names:
                bad(at + ("material",), f"{where}.material: {b.material!r} is not one of {sorted(p.material_names)}")
            mat = p.materials.get(b.material)
        shape_ok = True  # the shape's entries fit dim: its corners and extent can be checked
        for fname in ("min", "max", "center"):
            v = getattr(b.shape, fname, None)
            if v is not None and d is not None and len(v) != d:
                bad(at + ("shape", fname), f"{where}.shape.{fname}: needs {d} entries for dim={d}, got {len(v)}")
                shape_ok = False
        if b.shape.kind == "box" and shape_ok and len(b.shape.min) == len(b.shape.max):
            if any(lo >= hi for lo, hi in zip(b.shape.min, b.shape.max)):
                bad(at + ("shape",), f"{where}.shape: every min must be below its max")
                shape_ok = False
        elif b.shape.kind == "box":
            shape_ok = False
        if d is not None:
            if b.shape.kind == "cylinder" and d != 3:
                bad(at + ("shape",), f"{where}.shape: cylinder needs dim=3 (use sphere for a disc in 2D)")
            if b.shape.kind == "ring" and d == 1:
                bad(at + ("shape",), f"{where}.shape: ring needs dim 2 or 3")
            if b.shape.kind == "ring" and d == 3 and b.shape.length is None:
                bad(at + ("shape", "length"), f"{where}.shape.length: a ring in 3D needs an axial length")
            if b.velocity is not None and len(b.velocity) != d:
                bad(at + ("velocity",), f"{where}.velocity: needs {d} entries for dim={d}, got {len(b.velocity)}")
            g = b.velocity_gradient
            if g is not None and (len(g) != d or any(len(r) != d for r in g)):
                bad(at + ("velocity_gradient",), f"{where}.velocity_gradient: needs a {d}x{d} matrix")
            if b.velocity_mode is not None and d == 1:
                bad(at + ("velocity_mode",), f"{where}.velocity_mode: needs dim 2 or 3")
            if b.angular_velocity is not None:
                want = {1: 0, 2: 1, 3: 3}[d]
                if len(b.angular_velocity) != want:
                    bad(at + ("angular_velocity",), f"{where}.angular_velocity: needs {want} entries for dim={d}")
        s = b.initial_deviatoric_stress
        if s is not None:
            if d is not None and (len(s) != d or any(len(r) != d for r in s)):
                bad(at + ("initial_deviatoric_stress",), f"{where}.initial_deviatoric_stress: needs a {d}x{d} matrix")
            elif d is not None and any(abs(s[a][c] - s[c][a]) > 1e-9 * (1.0 + abs(s[a][c])) for a in range(d) for c in range(d)):
                bad(at + ("initial_deviatoric_stress",), f"{where}.initial_deviatoric_stress: must be symmetric")
            if mat is not None and mat.strength.kind == "none":
                bad(at + ("initial_deviatoric_stress",), f"{where}.initial_deviatoric_stress: material {b.material!r} has no strength")
        if mat is not None and mat.eos.kind == "ideal_gas" and b.internal_energy is None and b.pressure is None:
            bad(at + ("internal_energy",), f"{where}.internal_energy: an ideal-gas body needs internal_energy or pressure")
        if b.internal_energy is not None and b.pressure is not None:
            bad(at + ("pressure",), f"{where}.pressure: give internal_energy or pressure, not both")
        if mat is not None and b.pressure is not None:
            if mat.eos.kind not in ("ideal_gas", "stiffened_gas"):
                bad(at + ("pressure",), f"{where}.pressure: only gas EOS bodies (ideal_gas, stiffened_gas) take an initial pressure")
            if mat.eos.kind == "ideal_gas" and b.pressure < 0.0:
                bad(at + ("pressure",), f"{where}.pressure: an ideal gas cannot hold a negative pressure (e = p/((gamma-1) rho) < 0)")
            if mat.eos.kind == "stiffened_gas" and b.pressure <= -mat.eos.p_inf:
                bad(at + ("pressure",), f"{where}.pressure: must exceed -p_inf = {-mat.eos.p_inf:g} Pa (else c^2 <= 0)")
        vf = b.velocity_field
        if vf is not None and vf.center is not None and d is not None and len(vf.center) != d:
            bad(at + ("velocity_field", "center"), f"{where}.velocity_field.center: needs {d} entries for dim={d}")
        if mat is not None and b.initial_damage is not None and mat.fracture.kind == "none":
            bad(at + ("initial_damage",), f"{where}.initial_damage: material {b.material!r} has no fracture model (needs grady_kipp)")
        dx = b.dx or (p.resolution.dx if p.resolution is not None else None)
        if shape_ok and dx is not None and dx > 0.5 * _extent(b.shape):
            bad(at + ("dx",), f"{where}.dx: spacing {dx:g} m is too coarse for the body (smallest extent {_extent(b.shape):g} m)")
    if p.bodies is not None:
        names = [b.name for b in p.bodies if b is not None]
        if len(set(names)) != len(names):
            bad(("bodies",), "bodies: body names must be unique")
    # the rules over every material: only when all of them are valid
    mats = list(p.materials.values()) if p.material_names is not None and set(p.materials) == p.material_names else None
    if p.physics is not None:
        ph = p.physics
        if ph.gravity.kind == "uniform" and d is not None and len(ph.gravity.g) != d:
            bad(("physics", "gravity", "g"), f"physics.gravity.g: needs {d} entries for dim={d}")
        if mats is not None and ph.kernel_gradient_correction and all(m.strength.kind == "none" for m in mats):
            bad(("physics", "kernel_gradient_correction"),
                "physics.kernel_gradient_correction: needs a material with strength (any strength kind but none)")
        if ph.correction_order == 2 and not ph.kernel_gradient_correction:
            bad(("physics", "correction_order"), "physics.correction_order: 2 needs physics.kernel_gradient_correction = true (the stress "
                "divergence must use the velocity gradient's weights, or energy is not conserved)")
        if mats is not None and ph.density == "summation" and any(m.strength.kind != "none" for m in mats):
            bad(("physics", "density"), "physics.density: summation density is for fluids only; use continuity with strength")
    if p.boundaries is not None:
        for a, (lo, hi) in p.boundaries.periodic_domain().items():
            name, ax = f"periodic_{'xyz'[a]}", "xyz"[a]
            if d is not None and a >= d:
                bad(("boundaries", name), f"boundaries.{name}: a {d}D scene has no {ax} axis")
            elif lo >= hi:
                bad(("boundaries", name), f"boundaries.{name}: {ax}_min must be below {ax}_max")
            elif p.resolution is not None and any(b is not None for b in p.bodies or []):
                dx = max((b.dx or p.resolution.dx) for b in p.bodies if b is not None)
                reach = KERNEL_SUPPORT[p.resolution.kernel] * p.resolution.h_over_dx * dx
                if reach > 0.5 * (hi - lo):
                    bad(("boundaries", name), f"boundaries.{name}: the periodic length {hi - lo:g} m must exceed twice the "
                        f"kernel support ({reach:g} m at dx = {dx:g} m), or pairs across the seam are missed")
        for i, w in enumerate(p.boundaries.walls):
            if d is not None and (len(w.point) != d or len(w.normal) != d):
                bad(("boundaries", "walls", i), f"boundaries.walls[{i}]: point and normal need {d} entries")
            if math.sqrt(sum(x * x for x in w.normal)) < 1e-12:
                bad(("boundaries", "walls", i, "normal"), f"boundaries.walls[{i}].normal: must not be zero")
    if p.output is not None and p.time is not None and p.output.snapshot_interval > p.time.t_end:
        bad(("output", "snapshot_interval"), "output.snapshot_interval: larger than time.t_end, no snapshot would be written")
    if p.guards is not None and p.guards.min_neighbours >= p.guards.max_neighbours:
        bad(("guards", "min_neighbours"), "guards.min_neighbours: must be below guards.max_neighbours")
    for i, dep in enumerate(p.deposits or []):
        if d is not None and len(dep.center) != d:
            bad(("deposits", i, "center"), f"deposits[{i}].center: needs {d} entries for dim={d}, got {len(dep.center)}")
    # the stability limit reads every body's material and spacing
    if (p.integrator is not None and p.integrator.fixed_dt is not None and p.resolution is not None and p.bodies
            and all(b is not None and p.materials.get(b.material) is not None for b in p.bodies)):
        limit, who = _stability_limit(p)
        if p.integrator.fixed_dt > limit:
            bad(("integrator", "fixed_dt"),
                f"integrator.fixed_dt: {p.integrator.fixed_dt:g} s exceeds the explicit stability limit "
                f"h/(c + |v|) = {limit:.3g} s of body {who!r} (Courant number above 1 is unstable); "
                f"use at most {p.integrator.courant * limit:.3g} s or leave fixed_dt unset")
    return out


def body_sound_speed(sc: "Scenario", b) -> float:
    """A body's initial sound speed [m/s]: sqrt(gamma (gamma - 1) e) for an ideal gas, sqrt(gamma (p + p_inf) / rho)
    for a stiffened gas, the longitudinal wave speed of a solid."""
    m = sc.materials[b.material]
    if m.eos.kind == "ideal_gas":
        e = b.internal_energy if b.internal_energy is not None else (b.pressure or 0.0) / ((m.eos.gamma - 1.0) * m.density)
        return math.sqrt(m.eos.gamma * (m.eos.gamma - 1.0) * max(e, 0.0))
    if m.eos.kind == "stiffened_gas":
        return math.sqrt(max(m.eos.gamma * ((b.pressure or 0.0) + m.eos.p_inf) / m.density, 0.0))
    return m.longitudinal_wave_speed()


def _stability_limit(sc: "Scenario") -> tuple[float, str]:
    """Smallest h/(c + |v|) over the bodies' initial states [s] and the body that sets it.

    c is the longitudinal wave speed for solids and sqrt(gamma (gamma-1) e) for ideal gases (energy
    deposits are not included: the run-time time-step-collapse and finiteness guards cover those).
    """
    best, who = math.inf, ""
    for b in sc.bodies:
        dx = b.dx or sc.resolution.dx
        h = sc.resolution.h_over_dx * dx
        c = body_sound_speed(sc, b)
        v = math.sqrt(sum(x * x for x in (b.velocity or [0.0])))
        if b.velocity_field is not None:
            v += abs(b.velocity_field.speed)
        sig = c + v
        if sig > 0.0 and h / sig < best:
            best, who = h / sig, b.name
    return best, who


def _extent(shape) -> float:
    """Smallest extent of a shape [m]."""
    if shape.kind == "box":
        return min(hi - lo for lo, hi in zip(shape.min, shape.max))
    if shape.kind == "sphere":
        return 2.0 * shape.radius
    if shape.kind == "cylinder":
        return min(2.0 * shape.radius, shape.length)
    return shape.outer_radius - shape.inner_radius
