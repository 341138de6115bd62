"""Procedural EIF episodes: goals drawn from a generated house, verified by the expert.

The benchmark's dev files are a few hundred episodes in houses we can only
approximate; training data, ablations and stress tests need more, in houses
the simulator knows exactly. ``generate_episodes`` writes records in the
benchmark's own JSON format (paper-code-spec §1.1), so every consumer (the
loader, the evaluator, the agent) reads them unchanged; the only additions
are ``house_seed``/``house_scale``, which make ``load_eif_episode`` regenerate
the procedural house instead of rebuilding a ProcTHOR one, and ``group``.

How one episode is made (all draws from one seeded generator, so a seed
gives the same file):

1. a house: ``generate_house(house_seed, scale)``;
2. a task type of the requested group and its parameters, drawn from what
   that house contains (an object type present, a receptacle type present
   that accepts it, the appliance the task needs, ...), and an instruction
   from the group's templates;
3. the expert (:func:`~eif_agent.eval.expert.run_expert`) executes it; the
   draft is kept only if the expert meets the goal under the correct rules,
   the goal does not already hold at the start, and the evaluator's own
   group rule (:func:`~eif_agent.eval.episodes.classify_group`: names every
   goal class; < 15 expert steps is short) puts it in the requested group.
   Otherwise it is dropped and another draft is drawn.

Groups (paper-code-spec §1.3): *short* are the 7 ALFRED task types with
instructions that name the objects; *long* are multi-step types (several
objects, treatments combined, slicing) that also name every object and need
at least 15 expert steps; *abstract* instructions state a need ("I'm
thirsty", "make me something warm to eat") and name no goal object.
"""

from __future__ import annotations

import argparse
import json
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from eif_agent.errors import InvalidArgumentError

if TYPE_CHECKING:  # the simulator is imported where it is used, so `eif --help` stays instant
    import numpy as np

    from eif_agent.envs.house.catalog import Catalog
    from eif_agent.envs.house.episodes import PddlParams
    from eif_agent.envs.house.scene import House, SceneObject
    from eif_agent.eval.expert import ExpertResult

GROUPS = ("short", "long", "abstract")
SCALES = ("normal", "large")  # = episodes.HOUSE_SCALES (a test pins it), kept literal for a light import
MAX_TRIES_PER_EPISODE = 60  # drafts drawn per requested episode before giving up
#: Receptacle types a goal may name as the place to put something.
PARENTS = ("CounterTop", "DiningTable", "SideTable", "CoffeeTable", "Desk", "Dresser", "Sofa", "Bed", "ArmChair",
           "ShelvingUnit", "Shelf", "Cabinet", "GarbageCan", "TVStand", "Chair", "Stool", "Ottoman")
#: Where a served drink or meal goes in an abstract instruction.
SERVE_AT = ("DiningTable", "CoffeeTable", "Desk", "SideTable", "CounterTop")
LAMPS = ("DeskLamp", "FloorLamp")
FOODS = ("Apple", "Bread", "Egg", "Lettuce", "Potato", "Tomato")
DISHES = ("Plate", "Bowl", "Cup", "Mug")
SMALL_THINGS = ("Pen", "Pencil", "KeyChain", "CreditCard", "CellPhone", "Watch", "CD", "RemoteControl")
READING = ("Book", "Newspaper")
MOVABLE_RECEPS = ("Bowl", "Plate", "Pot", "Pan", "Mug", "Cup", "Box")
_RESOLUTION = 224  # the expert renders at the agent's resolution, so L* counts what the agent must do


# ----------------------------------------------------------------------------- words


def words(object_type: str) -> str:
    """``DiningTable`` -> "dining table", ``TVStand`` -> "TV stand", ``SinkBasin`` -> "sink"."""
    if object_type == "SinkBasin":
        return "sink"
    parts = re.findall(r"[A-Z]+(?=[A-Z][a-z])|[A-Z]?[a-z]+|[A-Z]+|\d+", object_type)
    return " ".join(p if p.isupper() and len(p) > 1 else p.lower() for p in parts)


def plural(object_type: str) -> str:
    w = words(object_type)
    return w + ("es" if w.endswith(("ch", "sh", "s", "x", "o")) else "s")


def a(object_type: str) -> str:
    w = words(object_type)
    return ("an " if w[0] in "aeiou" else "a ") + w


def listing(items: Sequence[str]) -> str:
    """"the apple", "the apple and the egg", "the apple, the egg and the pen"."""
    named = [f"the {words(t)}" for t in items]
    return named[0] if len(named) == 1 else ", ".join(named[:-1]) + " and " + named[-1]


def bench_name(object_type: str) -> str:
    """The benchmark's spelling in ``pddl_params`` and plans: the sink basin is ``Sink``."""
    return "Sink" if object_type == "SinkBasin" else object_type


# ----------------------------------------------------------------------------- house facts


class Facts:
    """What a house holds, by type, as the samplers need it."""

    def __init__(self, house: House, catalog: Catalog) -> None:
        self.house = house
        self.catalog = catalog
        self.by_type: dict[str, list[SceneObject]] = {}
        for o in house.objects:
            self.by_type.setdefault(o.object_type, []).append(o)
        objects = {o.object_id: o for o in house.objects}
        self.parent_types: dict[str, set[str]] = {
            t: {objects[o.parent_id].object_type for o in objs if o.parent_id in objects}
            for t, objs in self.by_type.items()
        }
        self.types = sorted(self.by_type)
        self.pickup = [t for t in self.types if catalog.get(t).pickupable and catalog.get(t).kind == "small"]
        self.has_faucet = "Faucet" in self.by_type and "SinkBasin" in self.by_type

    def present(self, types: Sequence[str]) -> list[str]:
        return [t for t in types if t in self.by_type]

    def count(self, object_type: str) -> int:
        return len(self.by_type.get(object_type, ()))

    def accepts(self, receptacle: str, object_type: str) -> bool:
        return self.catalog.get(receptacle).accepts(object_type)

    def parents_for(self, object_types: Sequence[str], pool: Sequence[str] = PARENTS) -> list[str]:
        """Parent types present that accept every one of ``object_types`` and hold none of them yet."""
        return [p for p in self.present(pool)
                if all(self.accepts(p, t) and p not in self.parent_types.get(t, set()) for t in object_types)]

    def prep(self, receptacle: str) -> str:
        return "in" if self.catalog.get(receptacle).contain == "in" else "on"


@dataclass(frozen=True)
class Draft:
    """A candidate episode before the expert has checked it."""

    task_type: str
    params: PddlParams
    instruction: str
    thought: str


Sampler = Callable[["np.random.Generator", "Facts"], "Draft | None"]


def _choice(rng: np.random.Generator, items: Sequence[Any]) -> Any:
    return items[int(rng.integers(len(items)))] if items else None


def _pp(obj: str | Sequence[str] = "", parent: str = "", mrecep: str = "", toggle: str = "",
        sliced: bool = False) -> PddlParams:
    from eif_agent.envs.house.episodes import PddlParams

    objs = obj if isinstance(obj, str) else ", ".join(obj)
    return PddlParams(objs, bench_name(parent), bench_name(mrecep), toggle, sliced)


def _say(rng: np.random.Generator, options: Sequence[str], **kw: str) -> str:
    return str(_choice(rng, options)).format(**kw)


# ----------------------------------------------------------------------------- short (ALFRED types)


def _short_simple(rng: np.random.Generator, f: Facts) -> Draft | None:
    obj = _choice(rng, [t for t in f.pickup if f.parents_for([t])])
    if obj is None:
        return None
    parent = _choice(rng, f.parents_for([obj]))
    sliced = f.catalog.get(obj).sliceable and f.present(("Knife", "ButterKnife")) != [] and rng.random() < 0.3
    kw = {"o": words(obj), "ao": a(obj), "p": words(parent), "in": f.prep(parent)}
    if sliced:
        text = _say(rng, ("Put a slice of {o} {in} the {p}.", "Cut the {o} and place a slice {in} the {p}."), **kw)
    else:
        text = _say(rng, ("Put {ao} {in} the {p}.", "Place the {o} {in} the {p}.", "Move {ao} to the {p}."), **kw)
    return Draft("pick_and_place_simple", _pp(obj, parent, sliced=sliced), text,
                 f"The task is to put {'a slice of ' if sliced else ''}{kw['ao']} {kw['in']} the {kw['p']}. "
                 f"I'll {'slice it and ' if sliced else ''}pick it up and set it down there.")


def _short_two(rng: np.random.Generator, f: Facts) -> Draft | None:
    doubles = [t for t in f.pickup if f.count(t) >= 2 and f.parents_for([t])]
    if doubles and rng.random() < 0.5:
        obj = _choice(rng, doubles)
        parent = _choice(rng, f.parents_for([obj]))
        text = _say(rng, ("Put two {os} {in} the {p}.", "Place both {os} {in} the {p}."), os=plural(obj),
                    p=words(parent), **{"in": f.prep(parent)})
        return Draft("pick_two_obj_and_place", _pp(obj, parent), text,
                     f"Two {plural(obj)} must end up {f.prep(parent)} the {words(parent)}; I'll carry them one by one.")
    pairs = [(x, y) for i, x in enumerate(f.pickup) for y in f.pickup[i + 1:] if f.parents_for([x, y])]
    if not pairs:
        return None
    x, y = pairs[int(rng.integers(len(pairs)))]
    parent = _choice(rng, f.parents_for([x, y]))
    text = f"Put {listing([x, y])} {f.prep(parent)} the {words(parent)}."
    return Draft("pick_two_obj_and_place", _pp([x, y], parent), text,
                 f"Both the {words(x)} and the {words(y)} go {f.prep(parent)} the {words(parent)}.")


def _short_movable(rng: np.random.Generator, f: Facts) -> Draft | None:
    combos = [(o, m) for m in f.present(MOVABLE_RECEPS) for o in f.pickup
              if o != m and f.accepts(m, o) and f.parents_for([m])]
    if not combos:
        return None
    obj, m = combos[int(rng.integers(len(combos)))]
    parent = _choice(rng, f.parents_for([m]))
    text = f"Put {a(obj)} in {a(m)} and place the {words(m)} {f.prep(parent)} the {words(parent)}."
    return Draft("pick_and_place_with_movable_recep", _pp(obj, parent, m), text,
                 f"The {words(obj)} rides in the {words(m)}, which goes {f.prep(parent)} the {words(parent)}.")


def _treatable(f: Facts, appliance: str) -> list[str]:
    """Object types present that the appliance the treatment needs accepts (sink basin, microwave, fridge)."""
    if appliance not in f.by_type or (appliance == "SinkBasin" and not f.has_faucet):
        return []
    return [t for t in f.pickup if f.accepts(appliance, t)]


_TREAT = {
    "clean": ("SinkBasin", "pick_clean_then_place_in_recep", "Faucet",
              ("Rinse {ao} and put it {in} the {p}.", "Wash the {o} in the sink, then place it {in} the {p}.")),
    "heat": ("Microwave", "pick_heat_then_place_in_recep", "Microwave",
             ("Heat {ao} in the microwave and put it {in} the {p}.", "Warm up the {o}, then put it {in} the {p}.")),
    "cool": ("Fridge", "pick_cool_then_place_in_recep", "",
             ("Chill {ao} in the fridge and put it {in} the {p}.", "Cool the {o}, then set it {in} the {p}.")),
}


def _short_treat(kind: str) -> Sampler:
    appliance, task, toggle, texts = _TREAT[kind]

    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        obj = _choice(rng, [t for t in _treatable(f, appliance) if f.parents_for([t], SERVE_AT)])
        if obj is None:
            return None
        parent = _choice(rng, f.parents_for([obj], SERVE_AT))
        text = _say(rng, texts, o=words(obj), ao=a(obj), p=words(parent), **{"in": f.prep(parent)})
        return Draft(task, _pp(obj, parent, toggle=toggle), text,
                     f"The {words(obj)} must be {kind}ed, then put {f.prep(parent)} the {words(parent)}.")

    return sample


def _short_look(rng: np.random.Generator, f: Facts) -> Draft | None:
    lamp, obj = _choice(rng, f.present(LAMPS)), _choice(rng, f.pickup)
    if lamp is None or obj is None:
        return None
    where = _choice(rng, sorted(f.parent_types.get(obj, set())))
    text = _say(rng, ("Examine the {o} under the {l}.", "Look at {ao} in the light of the {l}."),
                o=words(obj), ao=a(obj), l=words(lamp))
    return Draft("look_at_obj_in_light", _pp(obj, where or "", toggle=lamp), text,
                 f"I'll pick up the {words(obj)} and switch on the {words(lamp)} to look at it.")


# ----------------------------------------------------------------------------- long (named, >= 15 steps)


def _long_many(task: str) -> Sampler:
    """pick_and_place_hard / box_obj_in_recep: three or four named objects into one receptacle."""

    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        pool = ("Box",) if task == "box_obj_in_recep" else PARENTS
        parent = _choice(rng, f.present(pool))
        if parent is None:
            return None
        fits = [t for t in f.pickup if t != parent and f.accepts(parent, t) and parent not in f.parent_types.get(t, set())]
        if len(fits) < 3:
            return None
        k = 3 + int(rng.random() < 0.5)
        objs = [fits[int(i)] for i in sorted(rng.choice(len(fits), size=min(k, len(fits)), replace=False))]
        text = f"Put {listing(objs)} {f.prep(parent)} the {words(parent)}."
        return Draft(task, _pp(objs, parent), text,
                     f"{len(objs)} objects go {f.prep(parent)} the {words(parent)}: I'll carry them one at a time.")

    return sample


def _long_combo(task: str, steps: tuple[str, ...]) -> Sampler:
    """Treatments combined on one object (clean+heat, clean+cool, slice+heat, clean+slice)."""
    need = {"clean": "SinkBasin", "heat": "Microwave", "cool": "Fridge"}

    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        cands = f.pickup
        for s in steps:
            if s in need:
                ok = set(_treatable(f, need[s]))
                cands = [t for t in cands if t in ok]
            if s == "slice":
                if not f.present(("Knife", "ButterKnife")):
                    return None
                cands = [t for t in cands if f.catalog.get(t).sliceable]
        final = "Fridge" if task == "pick_clean_and_cool_obj" else None
        cands = [t for t in cands if final or f.parents_for([t])]
        obj = _choice(rng, cands)
        if obj is None:
            return None
        parent = final or _choice(rng, f.parents_for([obj]))
        kw = {"o": words(obj), "ao": a(obj), "p": words(parent), "in": f.prep(parent)}
        texts = {
            "pick_clean_heat_then_place_in_recep": "Wash {ao}, heat it in the microwave, then put it {in} the {p}.",
            "pick_clean_and_cool_obj": "Rinse {ao} in the sink and then chill it in the fridge.",
            "pick_slice_heat_then_place_in_recep": "Slice {ao}, heat a piece of it in the microwave and put it {in} the {p}.",
            "pick_clean_slice_obj_and_place": "Wash {ao}, put it {in} the {p} and slice it.",
            "pick_place_obj_in_recep_then_slice": "Put {ao} {in} the {p} and cut it into slices.",
        }
        toggle = "Microwave" if "heat" in steps else "Faucet" if "clean" in steps else ""
        return Draft(task, _pp(obj, parent, toggle=toggle, sliced="slice" in steps), texts[task].format(**kw),
                     f"The {words(obj)} needs: {', '.join(steps)}; it ends {kw['in']} the {kw['p']}.")

    return sample


def _long_toggle(task: str) -> Sampler:
    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        lamp = _choice(rng, f.present(LAMPS))
        parent = _choice(rng, f.present(PARENTS))
        if lamp is None or parent is None:
            return None
        fits = [t for t in f.pickup if f.accepts(parent, t) and parent not in f.parent_types.get(t, set())]
        if len(fits) < 2:
            return None
        objs = [fits[int(i)] for i in sorted(rng.choice(len(fits), size=min(3, len(fits)), replace=False))]
        put = f"put {listing(objs)} {f.prep(parent)} the {words(parent)}"
        text = (f"{put[0].upper()}{put[1:]}, then turn on the {words(lamp)}." if task == "pick_place_then_toggle_obj"
                else f"Turn on the {words(lamp)}, then {put}.")
        return Draft(task, _pp(objs, parent, toggle=lamp), text,
                     f"Several objects go {f.prep(parent)} the {words(parent)} and the {words(lamp)} must be on.")

    return sample


def _long_movable(task: str) -> Sampler:
    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        wash = set(_treatable(f, "SinkBasin"))
        heat = set(_treatable(f, "Microwave")) if task == "pick_clean_heat_obj_with_movable_recep" else None
        combos = [(o, m) for m in f.present(MOVABLE_RECEPS) for o in sorted(wash)
                  if o != m and f.accepts(m, o) and (heat is None or m in heat)]
        if not combos:
            return None
        obj, m = combos[int(rng.integers(len(combos)))]
        if heat is not None:
            text = f"Wash {a(obj)}, put it in {a(m)} and heat the {words(m)} in the microwave."
            return Draft(task, _pp(obj, "Microwave", m, "Faucet"), text,
                         f"The {words(obj)} is washed, put in the {words(m)}, and the {words(m)} is heated.")
        parent = _choice(rng, f.parents_for([m]))
        if parent is None:
            return None
        text = f"Wash {a(obj)}, put it in {a(m)} and put the {words(m)} {f.prep(parent)} the {words(parent)}."
        return Draft(task, _pp(obj, parent, m, "Faucet"), text,
                     f"The washed {words(obj)} goes in the {words(m)}, the {words(m)} {f.prep(parent)} the "
                     f"{words(parent)}.")

    return sample


# ----------------------------------------------------------------------------- abstract (names no goal object)


def _abstract_drink(rng: np.random.Generator, f: Facts) -> Draft | None:
    from eif_agent.eval.expert import DRINK_CONTAINERS

    drinks = [t for t in f.present(DRINK_CONTAINERS) if f.has_faucet]
    serve = _choice(rng, f.parents_for(drinks[:1], SERVE_AT)) if drinks else None
    if serve is None:
        return None
    text = _say(rng, ("I'm thirsty, could you bring me some water at the {p}?", "I need a drink on the {p}.",
                      "Get me something to drink, please; I'm at the {p}."), p=words(serve))
    return Draft("get_a_drink_and_put_in_recep", _pp(drinks, serve, ",", "Faucet"), text,
                 f"A drink means a container filled with water at the sink, served on the {words(serve)}.")


def _abstract_food(task: str, texts: tuple[str, ...], sliced: bool = False) -> Sampler:
    appliance = {"pick_heat_then_place_in_recep": "Microwave", "pick_cool_then_place_in_recep": "Fridge",
                 "pick_slice_heat_then_place_in_recep": "Microwave", "pick_clean_and_cool_obj": "Fridge"}[task]

    def sample(rng: np.random.Generator, f: Facts) -> Draft | None:
        foods = [t for t in f.present(FOODS) if t in _treatable(f, appliance)]
        if sliced:
            foods = [t for t in foods if f.catalog.get(t).sliceable] if f.present(("Knife", "ButterKnife")) else []
        if task == "pick_clean_and_cool_obj":
            foods = [t for t in foods if t in _treatable(f, "SinkBasin")]
            serve: str | None = "Fridge"
        else:
            serve = _choice(rng, f.parents_for(foods[:1], SERVE_AT)) if foods else None
        if not foods or serve is None:
            return None
        toggle = "Microwave" if appliance == "Microwave" else "Faucet" if task == "pick_clean_and_cool_obj" else ""
        text = _say(rng, texts, p=words(serve), **{"in": f.prep(serve)})
        return Draft(task, _pp(foods, serve, toggle=toggle, sliced=sliced), text,
                     f"Any of {', '.join(words(t) for t in foods)} will do; it ends up in/on the {words(serve)}.")

    return sample


def _abstract_wash_dish(rng: np.random.Generator, f: Facts) -> Draft | None:
    dishes = [t for t in f.present(DISHES) if t in _treatable(f, "SinkBasin")]
    shelf = _choice(rng, f.parents_for(dishes[:1], ("Cabinet", "ShelvingUnit", "Shelf", "CounterTop"))) if dishes else None
    if shelf is None:
        return None
    text = _say(rng, ("One of the dishes is dirty; wash it and put it away {in} the {p}.",
                      "Clean a dish and put it back {in} the {p}."), p=words(shelf), **{"in": f.prep(shelf)})
    return Draft("pick_clean_then_place_in_recep", _pp(dishes, shelf, toggle="Faucet"), text,
                 f"Any dish ({', '.join(words(t) for t in dishes)}) washed at the sink and put {f.prep(shelf)} the "
                 f"{words(shelf)}.")


def _abstract_tidy(rng: np.random.Generator, f: Facts) -> Draft | None:
    box = "Box" if "Box" in f.by_type else None
    things = [t for t in f.present(SMALL_THINGS) if box and f.accepts(box, t) and box not in f.parent_types.get(t, set())]
    if box is None or len(things) < 2:
        return None
    objs = [things[int(i)] for i in sorted(rng.choice(len(things), size=min(2, len(things)), replace=False))]
    text = _say(rng, ("Tidy up: put the small things lying around into a box.", "Clear away the clutter into a box."))
    # the expert boxes the two drawn things; any small thing the box takes meets the request
    accepted = ", ".join(t for t in things if t not in objs)
    return Draft("box_obj_in_recep", replace(_pp(objs, box), object_accepted=accepted), text,
                 f"The clutter ({', '.join(words(t) for t in objs)}) goes into the box; any small thing "
                 "lying around will do.")


def _abstract_read(rng: np.random.Generator, f: Facts) -> Draft | None:
    reading, lamps = f.present(READING), f.present(LAMPS)
    if not reading or not lamps:
        return None
    text = _say(rng, ("I want to read something, but it is too dark.", "Bring me something to read and give me some light."))
    # the request names no lamp, so any lamp in the house gives the light (a goal naming one would be arbitrary)
    return Draft("look_at_obj_in_light", _pp(reading, "", toggle=", ".join(lamps)), text,
                 f"Something to read ({', '.join(words(t) for t in reading)}) held under a "
                 f"{' or a '.join(words(t) for t in lamps)}.")


def _abstract_from_storage(rng: np.random.Generator, f: Facts) -> Draft | None:
    inside = sorted({t for t in f.pickup if "Fridge" in f.parent_types.get(t, set()) and t in FOODS})
    serve = _choice(rng, f.parents_for(inside[:1], SERVE_AT)) if inside else None
    if serve is None:
        return None
    text = _say(rng, ("Get me a snack from the fridge and put it {in} the {p}.",
                      "I'm hungry; take something out of the fridge and leave it {in} the {p}."),
                p=words(serve), **{"in": f.prep(serve)})
    return Draft("pick_obj_then_open_recep_and_place", _pp(inside, serve), text,
                 f"Anything edible from the fridge ({', '.join(words(t) for t in inside)}) onto the {words(serve)}.")


SAMPLERS: dict[str, tuple[Sampler, ...]] = {
    "short": (_short_simple, _short_two, _short_movable, _short_treat("clean"), _short_treat("heat"),
              _short_treat("cool"), _short_look),
    "long": (
        _long_many("pick_and_place_hard"), _long_many("box_obj_in_recep"),
        _long_combo("pick_clean_heat_then_place_in_recep", ("clean", "heat")),
        _long_combo("pick_clean_and_cool_obj", ("clean", "cool")),
        _long_combo("pick_slice_heat_then_place_in_recep", ("slice", "heat")),
        _long_combo("pick_clean_slice_obj_and_place", ("clean", "slice")),
        _long_toggle("pick_place_then_toggle_obj"), _long_toggle("toggle_obj_then_pick_place_obj"),
        _long_movable("pick_clean_heat_obj_with_movable_recep"),
        _long_movable("pick_wash_obj_then_place_in_recep_with_movable_recep"),
    ),
    "abstract": (
        _abstract_drink,
        _abstract_food("pick_heat_then_place_in_recep", ("I'd like something warm to eat at the {p}.",
                                                          "Could you warm up something to eat and serve it {in} the {p}?")),
        _abstract_food("pick_cool_then_place_in_recep", ("I want something cold to eat at the {p}.",
                                                          "It's hot today; serve me something chilled {in} the {p}.")),
        _abstract_food("pick_slice_heat_then_place_in_recep", ("Please cut up something to eat, warm it, and serve it at the {p}.",
                                                                "Make me a quick warm breakfast of sliced food at the {p}."),
                      sliced=True),  # the goal checks slicing and heating: the request must ask for both
        _abstract_food("pick_clean_and_cool_obj", ("Wash something fresh and keep it cold for later.",)),
        _abstract_wash_dish, _abstract_tidy, _abstract_read, _abstract_from_storage,
    ),
}


# ----------------------------------------------------------------------------- records


def _tuple(o: SceneObject) -> str:
    return f"({round(o.x, 2)}, {round(o.z, 2)}, {round(o.size_x, 2)}, {round(o.size_z, 2)})"


def object_list(house: House, used: Sequence[str], catalog: Catalog) -> str:
    """The ``input`` string: one entry per category, the plan's own instance where it used one.

    Parts (sink basins, drawers, stove burners) are left out as in the
    benchmark files, doors and windows are spelled ``door``/``window``.
    """
    by_id = {o.object_id: o for o in house.objects}
    chosen: dict[str, SceneObject] = {}
    for oid in used:
        o = by_id.get(oid) or by_id.get(oid.rsplit("|", 1)[0])  # a slice lists its whole object
        if o is not None:
            chosen.setdefault(bench_name(o.object_type), o)
    for o in house.objects:
        if catalog.get(o.object_type).kind == "part":
            continue
        chosen.setdefault(bench_name(o.object_type), o)
    rename = {"Doorway": "door", "Window": "window"}
    return "[" + ", ".join(f"{rename.get(name, name)}: {_tuple(o)}" for name, o in chosen.items()) + "]"


def episode_record(draft: Draft, house: House, house_seed: int, scale: str, group: str, expert: ExpertResult,
                   catalog: Catalog) -> dict[str, Any]:
    """A benchmark-format record (paper-code-spec §1.1) plus ``house_seed``, ``house_scale``, ``group``."""
    output = expert.output()
    p = draft.params
    return {
        "instruction": draft.instruction,
        "thought": draft.thought,
        "task_type": draft.task_type,
        "pddl_params": {"object_target": p.object_target, "parent_target": p.parent_target,
                        "mrecep_target": p.mrecep_target, "toggle_target": p.toggle_target,
                        "object_sliced": p.object_sliced,
                        **({"object_accepted": p.object_accepted} if p.object_accepted else {})},
        "output": output,
        "input": object_list(house, [s.object_id for s in expert.plan], catalog),
        "positions_set": "[" + ", ".join(f"({round(x, 2)}, {round(z, 2)})" for x, z in house.reachable) + "]",
        "house_id": int(house_seed),
        "object_name_list": [s["arg"] for s in output if s["action"] != "End"],
        "house_seed": int(house_seed),
        "house_scale": scale,
        "group": group,
    }


def _accept(record: dict[str, Any], expert: ExpertResult, group: str) -> bool:
    """The expert met the goal, the goal did not hold at the start, and the group rule agrees."""
    from eif_agent.envs.house.episodes import parse_episode
    from eif_agent.eval.episodes import classify_group

    if not expert.success or expert.trivial or expert.goal is None:
        return False
    return classify_group(parse_episode(record)) == group


# ----------------------------------------------------------------------------- API


def generate_episodes(n: int, scale: str = "normal", group: str = "short", seed: int = 0, *,
                      resolution: int = _RESOLUTION, progress: bool = False,
                      max_tries: int | None = None) -> list[dict[str, Any]]:
    """``n`` verified episodes of ``group`` in ``scale`` houses, identical for equal arguments.

    Each draft gets a fresh house (``house_seed`` drawn from ``seed``), so the
    episodes spread over many houses; ``max_tries`` bounds the drafts drawn
    (default ``MAX_TRIES_PER_EPISODE * n``) and raises if too few pass.
    """
    import numpy as np

    from eif_agent.envs.house.catalog import default_catalog
    from eif_agent.envs.house.env import HouseEnv
    from eif_agent.envs.house.procedural import generate_house
    from eif_agent.eval.expert import ExpertGoal, run_expert

    if group not in GROUPS:
        raise InvalidArgumentError(f"unknown group {group!r}", hint=f"use one of {', '.join(GROUPS)}")
    if scale not in SCALES:
        raise InvalidArgumentError(f"unknown scale {scale!r}", hint=f"use one of {', '.join(SCALES)}")
    if n < 0 or seed < 0:
        raise InvalidArgumentError(f"n and seed must be non-negative (got n={n}, seed={seed})")
    catalog = default_catalog()
    rng = np.random.default_rng([int(seed), GROUPS.index(group), SCALES.index(scale)])
    env = HouseEnv(width=resolution, height=resolution, catalog=catalog)
    samplers = SAMPLERS[group]
    limit = max_tries if max_tries is not None else MAX_TRIES_PER_EPISODE * max(n, 1)
    out: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=n, desc=f"episodes ({group}, {scale})", unit="ep")
    tries = 0
    try:
        while len(out) < n:
            if tries >= limit:
                raise InvalidArgumentError(
                    f"only {len(out)} of {n} {group} episodes passed the expert after {tries} drafts",
                    hint="try another seed or a larger max_tries")
            tries += 1
            house_seed = int(rng.integers(0, 2**31 - 1))
            house = generate_house(house_seed, scale, catalog=catalog)
            draft = samplers[int(rng.integers(len(samplers)))](rng, Facts(house, catalog))
            if draft is None:
                continue
            goal = ExpertGoal(draft.task_type, draft.params)
            expert = run_expert(env, house, goal)
            record = episode_record(draft, house, house_seed, scale, group, expert, catalog)
            if not _accept(record, expert, group):
                continue
            out.append(record)
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    return out


def write_episodes(records: list[dict[str, Any]], path: str | Path) -> Path:
    """Write ``records`` as one JSON list (the benchmark files' layout)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(records, indent=1) + "\n", encoding="utf-8")
    return path


# ----------------------------------------------------------------------------- CLI


def add_episodes_parser(sub: Any) -> argparse.ArgumentParser:
    """``eif episodes generate ...`` (``sub`` is the top-level ``add_subparsers`` object)."""
    p = sub.add_parser("episodes", help="procedural benchmark episodes (generate)")
    esub = p.add_subparsers(dest="episodes_command", required=True)
    g = esub.add_parser("generate", help="write verified episodes in generated houses, in the benchmark's format")
    g.add_argument("--n", type=int, default=10, help="number of episodes (default 10)")
    g.add_argument("--scale", choices=SCALES, default="normal", help="house scale (default normal)")
    g.add_argument("--group", choices=GROUPS, default="short", help="instruction group (default short)")
    g.add_argument("--seed", type=int, default=0, help="generator seed (default 0); equal seeds give equal files")
    g.add_argument("--out", required=True, help="output JSON file")
    g.add_argument("--resolution", type=int, default=_RESOLUTION,
                   help=f"frame size the expert renders at (default {_RESOLUTION}, the agent's)")
    g.set_defaults(func=cmd_episodes)
    return p


def cmd_episodes(args: argparse.Namespace) -> int:
    """Run ``eif episodes generate``: generate, write, print a one-line summary per group of task types."""
    if getattr(args, "episodes_command", "generate") != "generate":
        raise InvalidArgumentError(f"unknown episodes command {args.episodes_command!r}", hint="use: generate")
    records = generate_episodes(args.n, args.scale, args.group, args.seed, resolution=args.resolution,
                                progress=True)
    path = write_episodes(records, args.out)
    counts: dict[str, int] = {}
    for r in records:
        counts[r["task_type"]] = counts.get(r["task_type"], 0) + 1
    steps = [len(r["output"]) - 1 for r in records]
    print(f"wrote {len(records)} {args.group} episodes ({args.scale} houses) to {path}")
    if steps:
        print(f"  expert plan steps: min {min(steps)}, median {sorted(steps)[len(steps) // 2]}, max {max(steps)}")
    for task, k in sorted(counts.items()):
        print(f"  {k:4d}  {task}")
    return 0


__all__ = [
    "GROUPS",
    "Draft",
    "Facts",
    "add_episodes_parser",
    "cmd_episodes",
    "episode_record",
    "generate_episodes",
    "object_list",
    "write_episodes",
]
