"""Grounding a goal role ("the Cup to carry", "the table to put it on") in the agent's map.

Three cases, in order (the paper's claim is the third):

1. **Seen**: some class the role accepts is on the map → the nearest such
   object's handle (handles already given to another object role are
   skipped, so "two apples" means two different apples).
2. **Not seen yet** while the house is still being explored → the class
   itself; the controller explores for it. A receptacle role waits for its
   *first* class while its first class is unseen (where a thing goes is the
   request's choice); an object role takes the first of its classes seen.
3. **Known absent** (``MapView.exploration_done()``, or the planner's
   patience is spent, and no seen receptacle that usually keeps the class
   is left unopened: :func:`unopened_keepers`) → a *substitute*: a seen object that serves the same
   use, first from :data:`~eif_agent.models.commonsense.EQUIVALENTS` (a Mug
   for a Cup, a SideTable for a CoffeeTable), else the seen class nearest
   in the sentence encoder's space with cosine ≥ :data:`SUBSTITUTE_THRESHOLD`.
   The same happens at once, without waiting for exploration, when no class
   the role names can take the carried object at all (a Sofa never takes
   an Apple in ALFRED's table): then the most similar seen receptacle that
   can is used, whatever its similarity; likewise once exploration is
   done and every instance seen proved unusable (``MapView.unusable``: a
   full Dresser). Either way the stand-in must
   afford the role (pickupable to carry, a receptacle that accepts the
   carried type to put on, a knife to slice, a switch to toggle), because
   similar words are not always similar uses:
   "coffee table" is nearer "coffee machine" (0.68) than "side table" (0.59).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from eif_agent.envs.house.catalog import default_catalog
from eif_agent.errors import UnknownObjectTypeError
from eif_agent.models.base import KnownObjectView, MapView, Substitution, handle_class
from eif_agent.models.commonsense import EQUIVALENTS, STORAGE
from eif_agent.models.embeddings import class_vectors

#: Cosine a seen class needs to the wanted one to substitute for it when the table has no entry.
SUBSTITUTE_THRESHOLD = 0.6

RoleKind = Literal["object", "receptacle", "appliance", "tool", "toggle"]


@dataclass(frozen=True)
class Role:
    """One thing a plan needs: the classes that would do (best first) and what it must afford.

    ``holds`` names the object role a receptacle must accept (the parent of
    "put the apple on the table" must receive whatever the apple role became);
    ``must_fit`` the appliances an object's treatments put it in, so a
    stand-in for a Bottle to chill must fit in the Fridge (a SoapBottle,
    similar as the words are, does not). ``inside`` names the receptacle
    role an object is taken out of ("an item from the fridge"): only what
    was seen inside that receptacle grounds it, until the receptacle has
    been looked into and holds none of the classes (then any will do).
    """

    name: str
    classes: tuple[str, ...]
    kind: RoleKind
    holds: str | None = None
    must_fit: tuple[str, ...] = ()  # appliances a carried object must go into (heat: Microwave, ...)
    inside: str | None = None  # receptacle role the object comes out of


@dataclass(frozen=True)
class Grounding:
    """A role resolved: a handle when seen (or substituted), else a class to explore for."""

    value: str
    object_type: str
    known: bool
    substitution: Substitution | None = None
    alternatives: tuple[str, ...] = ()


def type_of(value: str, view: MapView) -> str:
    """The class behind a handle, also one the map no longer shows (held: ``Egg_1`` → ``Egg``)."""
    obj = view.get(value)
    return obj.object_type if obj is not None else handle_class(value)


def _affords(cls: str, role: Role, carried: str | None) -> bool:
    """Whether objects of ``cls`` can play ``role`` (see module docstring)."""
    try:
        spec = default_catalog().get(cls)
    except UnknownObjectTypeError:
        return False
    if role.kind == "object":
        return spec.pickupable and all(a not in default_catalog() or default_catalog().get(a).accepts(cls)
                                       for a in role.must_fit)
    if role.kind == "receptacle":
        return spec.receptacle and (carried is None or spec.accepts(carried) or carried not in default_catalog())
    if role.kind == "tool":
        return "Knife" in cls
    if role.kind == "toggle":
        return spec.toggleable
    return False  # appliances: heat is a Microwave, cooling a Fridge; no stand-in counts


def held_by_others(name: str, bound: Mapping[str, str], object_roles: Sequence[str]) -> list[str]:
    """The handles the other object roles are bound to: what role ``name`` must not take (sorted)."""
    return sorted({bound[r] for r in object_roles if r in bound and r != name})


def ground(
    role: Role,
    view: MapView,
    bound: Mapping[str, str],
    *,
    absent: bool,
    embedder: Any | None = None,
    object_roles: Sequence[str] = (),
    avoid: Sequence[str] = (),
) -> Grounding:
    """Resolve ``role`` against ``view`` (see module docstring).

    ``bound`` holds the groundings already made (from the done steps); a
    bound role stays bound unless the caller marked its handle unusable. ``absent`` says an unseen class may be
    replaced. ``object_roles`` are the other carried roles, whose handles
    this one must not reuse; ``avoid`` more handles it must not take.
    """
    if role.name in bound and bound[role.name] not in view.unusable:
        value = bound[role.name]
        return Grounding(value, type_of(value, view), view.get(value) is not None or value == view.held)
    exclude = [*(held_by_others(role.name, bound, object_roles) if role.kind == "object" else []), *view.unusable,
               *avoid]
    # every instance seen failed (full, out of reach): look for another while exploring, then substitute
    blocked = any(view.of_type(c) for c in role.classes) and not any(view.of_type(c, exclude) for c in role.classes)
    carried = type_of(bound[role.holds], view) if role.holds and role.holds in bound else None
    if role.kind == "object" and view.held and view.held not in exclude:
        held_type = type_of(view.held, view)
        if held_type in role.classes:
            return Grounding(view.held, held_type, True)
    source = bound.get(role.inside) if role.inside else None
    if source is not None:
        inside = [o for cls in role.classes for o in view.of_type(cls, exclude) if o.receptacle == source]
        if inside:
            return Grounding(inside[0].handle, inside[0].object_type, True, alternatives=role.classes)
        if source not in view.searched and source not in view.opened:
            return Grounding(role.classes[0], role.classes[0], False, alternatives=role.classes[1:])
        # looked inside and none of the classes is there: the request's source is out of them; any will do
    # where the thing goes is the request's own choice: the first-named place is waited for while the
    # house is explored (a counter seen first does not make the table the request meant a counter);
    # which cup carries the drink is not, so an object role takes the first class seen
    wait_for_first = role.kind == "receptacle" and not absent and len(role.classes) > 1
    for i, cls in enumerate(role.classes):
        found = [o for o in view.of_type(cls, exclude) if _fits(o, role, carried)]
        if found:
            return Grounding(found[0].handle, found[0].object_type, True, alternatives=role.classes)
        if wait_for_first and i == 0 and not view.of_type(cls):
            return Grounding(cls, cls, False)
    # "put the apple on the sofa": no class named can take what is carried, so waiting for one is pointless
    # (a named receptacle is never refused for its type: puts go with forceAction, as in ALFRED and the paper)
    infeasible = role.kind == "receptacle" and carried in default_catalog() and not any(
        _is_receptacle(c) for c in role.classes)
    if not infeasible and (not absent or (not blocked and unopened_keepers(role.classes, view))):
        return Grounding(role.classes[0], role.classes[0], False, alternatives=role.classes[1:])
    # the request cannot be met as stated: the nearest feasible stand-in — but only for where things go;
    # the object an instruction is about (the tomato to inspect) is only replaced by a close equivalent
    anything = infeasible or (blocked and role.kind != "object")
    sub = substitute(role, view, exclude, carried, embedder, min_similarity=-1.0 if anything else None)
    if sub is not None and blocked and not infeasible:
        sub = sub.model_copy(update={"why": "unusable"})
    if sub is not None and infeasible:
        sub = sub.model_copy(update={"reason": f"{_a(role.classes[0])} does not take {_a(str(carried))}; {sub.reason}",
                                     "why": "infeasible"})
    if sub is not None:
        return Grounding(sub.used, sub.used_type, True, substitution=sub)
    return Grounding(role.classes[0], role.classes[0], False, alternatives=role.classes[1:])


def may_keep(receptacle_type: str, classes: Sequence[str], usual: bool = True) -> bool:
    """Whether a closed receptacle of this type may hide one of ``classes``: the catalog lets it hold one
    and, with ``usual``, :data:`~eif_agent.models.commonsense.STORAGE` says such things are kept there.

    A lidless deep container (a garbage can: ``ObjectSpec.deep_open_top``) hides its floor too, from
    all but a look over its rim; no such thing is *kept* there, so it counts only without ``usual``."""
    cat = default_catalog()
    if receptacle_type not in cat:
        return False
    spec = cat.get(receptacle_type)
    if not (spec.openable or spec.deep_open_top) or not spec.receptacle:
        return False
    held = set(classes) & set(spec.receives)
    return bool(held & STORAGE.get(spec.name, frozenset()) if usual else held)


def unopened_keepers(classes: Sequence[str], view: MapView) -> list[KnownObjectView]:
    """Seen receptacles, never opened and still usable, where one of ``classes`` is usually kept.

    Why the planner asks: "explored" means no floor is left unseen, not
    that every cabinet was looked into. A bowl kept in a cabinet the search
    had not opened yet was replaced by a pot at once, as soon as the last
    frontier was visited (long_large_40:1). While such a place is left the
    class is not known absent; the controller's search opens it next.
    """
    return [o for o in view.known_objects
            if o.handle not in view.opened and o.handle not in view.searched and o.handle not in view.unusable
            and may_keep(o.object_type, classes)]


def _a(name: str) -> str:
    """ "a Sofa", "an Apple"."""
    return f"{'an' if name[:1].lower() in 'aeiou' else 'a'} {name}"


def _fits(obj: KnownObjectView, role: Role, carried: str | None) -> bool:
    """A seen instance of a *named* class fits a receptacle role if it is a receptacle at all.

    The instruction named it, and the agent puts with ``forceAction`` (ALFRED's
    and the paper's setting), so "the spray bottle on the sink" goes on the
    sink even though ALFRED's table lists no SprayBottle for it. Substitutes
    are still chosen among classes that accept the carried type.
    """
    if role.kind != "receptacle" or carried is None:
        return True
    return _is_receptacle(obj.object_type)


def _is_receptacle(cls: str) -> bool:
    try:
        return default_catalog().get(cls).receptacle
    except UnknownObjectTypeError:
        return True  # a class the catalog does not know: let the simulator decide


def substitute(
    role: Role, view: MapView, exclude: Sequence[str], carried: str | None, embedder: Any | None,
    min_similarity: float | None = None,
) -> Substitution | None:
    """A seen object that serves the role's use, by the equivalence table, then by embedding.

    ``min_similarity`` defaults to :data:`SUBSTITUTE_THRESHOLD`; the caller
    lowers it when the request cannot be met as stated (no named receptacle
    accepts the carried type), where the nearest feasible stand-in is better
    than none.
    """
    threshold = SUBSTITUTE_THRESHOLD if min_similarity is None else min_similarity
    wanted = role.classes[0]
    for want in role.classes:
        for eq in EQUIVALENTS.get(want, ()):
            found = [o for o in view.of_type(eq, exclude) if _affords(o.object_type, role, carried)]
            if found:
                return Substitution(wanted=wanted, used=found[0].handle, used_type=found[0].object_type,
                                    reason=f"equivalence table: {_a(eq)} serves the use of {_a(want)}")
    if embedder is None or role.kind in ("appliance", "object"):
        # the thing an instruction is about is replaced only by a listed equivalent: a name that merely
        # sounds close ("SoapBottle" for a drink's "Bottle") does not serve the same use
        return None
    seen = [c for c in view.classes() if c not in role.classes and _affords(c, role, carried)
            and view.of_type(c, exclude)]
    if not seen:
        return None
    vecs = class_vectors(embedder, [*role.classes, *seen])
    wanted_v, seen_v = vecs[: len(role.classes)], vecs[len(role.classes):]
    sims = (seen_v @ wanted_v.T).max(axis=1)
    best = int(sims.argmax())
    if float(sims[best]) < threshold:
        return None
    obj = view.of_type(seen[best], exclude)[0]
    return Substitution(wanted=wanted, used=obj.handle, used_type=obj.object_type,
                        reason=f"embedding similarity {float(sims[best]):.2f} to {wanted}")
