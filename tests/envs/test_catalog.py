"""The packaged object catalog: coverage, ALFRED semantics, and reproducibility.

These checks guard what the simulator relies on: every benchmark object name
resolves, the receptacle relation matches ALFRED, affordances match the
ProcTHOR asset DB, and ``data/catalog.json`` is exactly what
``scripts/build_catalog.py`` produces.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from eif_agent.envs.house.catalog import Catalog, ObjectSpec, default_catalog, load_catalog
from eif_agent.errors import UnknownObjectTypeError

REPO_ROOT = Path(__file__).resolve().parents[2]
BUILD_SCRIPT = REPO_ROOT / "scripts" / "build_catalog.py"
CATALOG_JSON = REPO_ROOT / "eif_agent" / "envs" / "house" / "data" / "catalog.json"

# The object names that appear in the eif_unknown benchmark inputs (short_dev, hard_dev).
BENCHMARK_TYPES = (
    "AlarmClock", "Apple", "ArmChair", "BaseballBat", "BasketBall", "Bed", "Book", "Boots",
    "Bottle", "Bowl", "Box", "Bread", "ButterKnife", "CD", "Candle", "Cart", "CellPhone",
    "Chair", "Cloth", "ClothesDryer", "CoffeeMachine", "CoffeeTable", "CounterTop",
    "CreditCard", "Cup", "Desk", "DeskLamp", "DiningTable", "DishSponge", "DogBed", "Dresser",
    "Dumbbell", "Egg", "Faucet", "Fork", "Fridge", "GarbageBag", "GarbageCan", "HousePlant",
    "Kettle", "KeyChain", "Knife", "Ladle", "Laptop", "LaundryHamper", "Lettuce", "Microwave",
    "Mug", "Newspaper", "Ottoman", "Painting", "Pan", "PaperTowelRoll", "Pen", "Pencil",
    "PepperShaker", "Pillow", "Plate", "Plunger", "Pot", "Potato", "RemoteControl", "Safe",
    "SaltShaker", "ShelvingUnit", "SideTable", "Sink", "SoapBar", "SoapBottle", "Sofa",
    "Spatula", "Spoon", "SprayBottle", "Statue", "Stool", "TVStand", "TableTopDecor",
    "TeddyBear", "Television", "TennisRacket", "TissueBox", "Toaster", "Toilet", "ToiletPaper",
    "Tomato", "VacuumCleaner", "Vase", "WashingMachine", "Watch", "WineBottle", "door",
    "window",
)  # fmt: skip

# iTHOR/ALFRED types the ProcTHOR DB lacks (thor-alfred-spec §2.1-2.3), and slices.
ALFRED_ONLY_TYPES = (
    "Bathtub", "BathtubBasin", "Cabinet", "Curtains", "Drawer", "LaundryHamperLid", "Mirror",
    "PaintingHanger", "PaperTowel", "Poster", "Shelf", "ShowerDoor", "ShowerGlass", "SinkBasin",
    "StoveBurner", "StoveKnob", "ToiletPaperRoll",
)  # fmt: skip
SLICED_TYPES = (
    "AppleSliced", "BreadSliced", "EggCracked", "LettuceSliced", "PotatoSliced", "TomatoSliced",
)  # fmt: skip


def _asset_db_path() -> Path:
    env = os.environ.get("EIF_PROCTHOR_ASSET_DB")
    if env:
        return Path(env)
    return REPO_ROOT.parent / "shared" / "data" / "procthor" / "asset-database.json"


@pytest.fixture(scope="module")
def catalog() -> Catalog:
    return default_catalog()


@pytest.fixture(scope="module")
def asset_db_path() -> Path:
    path = _asset_db_path()
    if not path.is_file():
        pytest.skip(f"ProcTHOR asset DB not found at {path}; set EIF_PROCTHOR_ASSET_DB to run this")
    return path


def test_benchmark_count_is_92() -> None:
    """The hard-coded list is the full set of names seen in the benchmark inputs."""
    assert len(BENCHMARK_TYPES) == len(set(BENCHMARK_TYPES)) == 92


@pytest.mark.parametrize("name", BENCHMARK_TYPES)
def test_benchmark_types_resolve(catalog: Catalog, name: str) -> None:
    assert catalog.get(name).name == catalog.canonical(name)


def test_lowercase_door_and_window_resolve(catalog: Catalog) -> None:
    """The benchmark writes doors and windows in lower case."""
    assert catalog.canonical("door") == "Doorway"
    assert catalog.canonical("Door") == "Doorway"
    assert catalog.canonical("window") == "Window"
    assert catalog.get("door").mount == "wall"


def test_alfred_only_and_sliced_types_present(catalog: Catalog) -> None:
    for name in (*ALFRED_ONLY_TYPES, *SLICED_TYPES):
        assert name in catalog, name
        assert catalog.canonical(name) == name


def test_every_asset_db_type_present(catalog: Catalog, asset_db_path: Path) -> None:
    db_types = json.loads(asset_db_path.read_text())
    assert len(db_types) == 109
    missing = sorted(t for t in db_types if t not in catalog or catalog.canonical(t) != t)
    assert not missing


def test_glassbottle_is_bottle(catalog: Catalog) -> None:
    """ALFRED says Glassbottle where ProcTHOR says Bottle: one type, both spellings."""
    assert catalog.canonical("Glassbottle") == "Bottle"
    for receptacle in ("Fridge", "Microwave", "Cabinet", "SinkBasin", "Box", "Plate"):
        assert catalog.get(receptacle).accepts(catalog.canonical("Glassbottle")), receptacle


def test_receives_names_canonical_catalog_types(catalog: Catalog) -> None:
    for spec in catalog:
        for obj in spec.receives:
            assert obj in catalog and catalog.canonical(obj) == obj, (spec.name, obj)


def test_receptacle_flag_matches_relation(catalog: Catalog) -> None:
    """A receptacle with an empty list (or a list on a non-receptacle) is a build bug."""
    for spec in catalog:
        assert spec.receptacle == bool(spec.receives), spec.name
        assert (spec.contain is not None) == spec.receptacle, spec.name


def test_alfred_receptacle_spot_checks(catalog: Catalog) -> None:
    fridge = catalog.get("Fridge")
    assert fridge.accepts("Apple") and fridge.accepts("AppleSliced") and fridge.accepts("Mug")
    assert not fridge.accepts("Laptop")
    microwave = catalog.get("Microwave")
    assert microwave.accepts("Egg") and not microwave.accepts("Lettuce")
    assert catalog.get("SinkBasin").accepts("Mug")
    assert catalog.get("Cup").receives == frozenset({"ButterKnife", "Fork", "Spoon"})
    assert catalog.get("Toaster").receives == frozenset({"BreadSliced"})
    assert catalog.get("StoveBurner").receives == frozenset({"Kettle", "Pan", "Pot"})
    assert catalog.get("CoffeeMachine").receives == frozenset({"Mug"})
    # Desk excludes food and utensils; Dresser is Desk minus SoapBottle.
    desk, dresser = catalog.get("Desk"), catalog.get("Dresser")
    assert desk.accepts("Book") and not desk.accepts("Apple") and not desk.accepts("Knife")
    assert desk.accepts("SoapBottle") and not dresser.accepts("SoapBottle")
    # T excludes Pillow, Plunger and Towel.
    counter = catalog.get("CounterTop")
    assert counter.accepts("TomatoSliced") and counter.accepts("Kettle")
    assert not any(counter.accepts(t) for t in ("Pillow", "Plunger", "Towel"))


def test_fixtures_stand_on_surfaces(catalog: Catalog) -> None:
    """Surface-mounted fixtures appear in the receives of what they stand on."""
    assert catalog.get("CounterTop").accepts("Microwave")
    assert catalog.get("CounterTop").accepts("Sink")
    assert catalog.get("TVStand").accepts("Television")
    assert catalog.get("Desk").accepts("DeskLamp")
    for spec in catalog:
        if spec.mount == "surface" and not spec.pickupable:
            supports = catalog.receptacles_for(spec.name)
            assert supports, spec.name
            assert all(catalog.get(s).contain == "on" for s in supports), spec.name


def test_every_surface_small_object_has_a_receptacle(catalog: Catalog) -> None:
    """A pickupable that stands on surfaces must be placeable somewhere."""
    orphans = [s.name for s in catalog if s.pickupable and s.mount == "surface"]
    orphans = [n for n in orphans if not catalog.receptacles_for(n)]
    assert not orphans


def test_affordance_spot_checks(catalog: Catalog) -> None:
    apple = catalog.get("Apple")
    assert apple.sliceable and apple.pickupable and apple.slice_type == "AppleSliced"
    fridge = catalog.get("Fridge")
    assert fridge.openable and fridge.receptacle and fridge.cold_source and not fridge.pickupable
    microwave = catalog.get("Microwave")
    assert microwave.openable and microwave.toggleable and microwave.heat_source
    assert catalog.get("Faucet").toggleable
    assert catalog.get("FloorLamp").toggleable and catalog.get("DeskLamp").toggleable
    assert catalog.get("Bowl").is_movable_receptacle
    for name in ("Bowl", "Box", "Cup", "Mug", "Plate", "Pan", "Pot"):  # MOVABLE_RECEPTACLES
        assert catalog.get(name).is_movable_receptacle, name
    for name in ("Fridge", "Cabinet", "Microwave", "Drawer", "Safe", "Box"):  # OPENABLE_CLASS_LIST
        assert catalog.get(name).openable, name
    assert catalog.get("Potato").cookable and catalog.get("BreadSliced").cookable
    assert catalog.get("Egg").breakable and catalog.get("Mug").dirtyable
    assert catalog.get("SoapBottle").used_up and catalog.get("Kettle").can_fill


def test_sliceables_have_slice_types(catalog: Catalog) -> None:
    expected = {
        "Apple": ("AppleSliced", 8), "Bread": ("BreadSliced", 10), "Egg": ("EggCracked", 1),
        "Lettuce": ("LettuceSliced", 7), "Potato": ("PotatoSliced", 8),
        "Tomato": ("TomatoSliced", 7),
    }  # fmt: skip
    assert {s.name for s in catalog if s.sliceable} == set(expected)
    for name, (slice_type, count) in expected.items():
        spec = catalog.get(name)
        assert (spec.slice_type, spec.slice_count) == (slice_type, count)
        piece = catalog.get(slice_type)
        assert piece.pickupable and piece.kind == "small" and not piece.sliceable
        assert math.prod(piece.size) < math.prod(spec.size), slice_type


def test_sizes_plausible(catalog: Catalog) -> None:
    assert catalog.get("Fridge").size[1] == pytest.approx(1.84, abs=0.1)
    assert catalog.get("CounterTop").size[1] == pytest.approx(0.94, abs=0.01)
    assert catalog.get("Doorway").size[1] == pytest.approx(2.10, abs=0.05)
    assert catalog.get("Mug").size[1] == pytest.approx(0.10, abs=0.02)
    for spec in catalog:
        assert len(spec.size) == 3 and all(0 < v < 3.0 for v in spec.size), spec.name
        assert all(round(v, 3) == v for v in spec.size), spec.name
        if spec.kind == "small":
            assert max(spec.size) < 1.0, spec.name


def test_kind_and_mount_consistent(catalog: Catalog) -> None:
    """One rule per placement: wall things are structure, parts are parts, pickupables small."""
    for spec in catalog:
        assert (spec.kind == "structure") == (spec.mount == "wall"), spec.name
        assert (spec.kind == "part") == (spec.mount == "part"), spec.name
        assert (spec.kind == "small") == spec.pickupable, spec.name
        if spec.mount != "wall":
            assert spec.mount_height == 0.0, spec.name
    assert catalog.get("Painting").mount_height == pytest.approx(1.2)
    assert catalog.get("Window").mount_height == pytest.approx(0.9)
    assert catalog.get("Doorway").mount_height == 0.0
    assert catalog.get("SinkBasin").kind == "part"
    assert catalog.get("Microwave").mount == "surface"
    assert catalog.get("Fridge").mount == "floor"


def test_colours_unique_and_distinct(catalog: Catalog) -> None:
    colours = [spec.color for spec in catalog]
    assert len(set(colours)) == len(colours)
    for a, b in itertools.combinations(catalog, 2):
        assert math.dist(a.color, b.color) >= 20, (a.name, b.name)


def test_aliases_unique(catalog: Catalog) -> None:
    """An alias may belong to one type only and must not shadow another type's name."""
    owner: dict[str, str] = {spec.name.lower(): spec.name for spec in catalog}
    for spec in catalog:
        for alias in spec.aliases:
            assert owner.setdefault(alias.lower(), spec.name) == spec.name, (alias, spec.name)
    assert catalog.canonical("TV") == "Television"
    assert catalog.canonical("Remote") == "RemoteControl"


def test_unknown_type_raises_helpful_error(catalog: Catalog) -> None:
    with pytest.raises(UnknownObjectTypeError) as info:
        catalog.get("Hoverboard")
    text = str(info.value)
    assert "'Hoverboard'" in text and "build_catalog.py" in text
    assert "Hoverboard" not in catalog


def test_json_schema_matches_objectspec() -> None:
    """Every key is an ObjectSpec field, and types are sorted, so the file loads and diffs."""
    raw = json.loads(
        resources.files("eif_agent.envs.house").joinpath("data/catalog.json").read_text()
    )
    fields = {f.name for f in dataclasses.fields(ObjectSpec)}
    names = [entry["name"] for entry in raw["types"]]
    assert names == sorted(names) and len(names) == len(set(names))
    for entry in raw["types"]:
        assert set(entry) <= fields, set(entry) - fields
    assert "asset-database.json" in raw["source"] and "ALFRED" in raw["source"]
    assert "Apache-2.0" in raw["source"]


def test_build_script_reproduces_committed_file(tmp_path: Path, asset_db_path: Path) -> None:
    out = tmp_path / "catalog.json"
    proc = subprocess.run(
        [sys.executable, str(BUILD_SCRIPT), "--asset-db", str(asset_db_path), "--out", str(out)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes() == CATALOG_JSON.read_bytes(), "rerun scripts/build_catalog.py"
    assert len(load_catalog(out)) == len(default_catalog())


def test_deep_lidless_containers_are_looked_into_from_above() -> None:
    """A garbage can's or a bathtub's floor hides behind the rim; a sink basin's shows from across a room."""
    cat = default_catalog()
    deep = {spec.name for spec in cat if spec.deep_open_top}
    assert deep == {"GarbageCan", "BathtubBasin"}
    assert not cat.get("Box").deep_open_top and cat.get("Box").opens_on_top  # a box has flaps: it is opened
