"""The API reference's directives and its cross-references.

Each public name is documented once: a name of ``delta_pin.__all__`` as ``delta_pin.<name>`` (on the topic page
that lists it in an ``api-names`` directive), a subpackage's other public names (its ``__all__``) under the
subpackage's path (``api-subpackage``). The docstrings refer to things where they are defined
(``:class:`~delta_pin.params.DeltaParams```); :func:`resolve_alias` links such a reference to the entry that
documents the same object, and :func:`undocumented_but_real` keeps a nitpicky build quiet only about names that
exist in the package but are not public (shown as code, not linked) and about the third-party types of the
signatures when their inventories are not loaded (intersphinx is off without the network).

Directives (inside ``{eval-rst}`` blocks of the MyST pages):

``.. api-names::`` with one name of ``delta_pin.__all__`` per content line
    a summary table of the names, then each one's full entry.
``.. api-subpackage:: delta_pin.cycle``
    the subpackage's docstring, its public names that ``delta_pin`` itself exports (linked to their entries), and
    a summary table and the full entry of each of the others.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
import types
from collections.abc import Iterable

PACKAGE = "delta_pin"

EXTERNAL_PREFIXES = ("numpy.", "np.", "numpy", "scipy.", "pinocchio.", "pin.", "mujoco.", "matplotlib.", "meshcat.",
                     "optuna.", "distributed.", "casadi.", "sklearn.", "rosbags.", "mcap.", "tqdm.", "NDArray",
                     "ArrayLike", "npt.")
"""Where the third-party types of the signatures come from: unresolved without their inventories."""


def public_names() -> list[str]:
    """``delta_pin.__all__``."""
    return list(importlib.import_module(PACKAGE).__all__)


def subpackage_names(subpackage: str) -> list[str]:
    """The subpackage's ``__all__`` (empty when it declares none)."""
    return list(getattr(importlib.import_module(subpackage), "__all__", ()))


def lookup(dotted: str) -> object:
    """The object ``delta_pin.a.b.C.d`` names: the longest importable module prefix, then attributes.

    Raises:
        LookupError: nothing of that name.
    """
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        try:
            for name in parts[i:]:
                obj = getattr(obj, name)
        except AttributeError:
            break
        return obj
    raise LookupError(dotted)


def directive_for(obj: object) -> str:
    """The autodoc directive that documents ``obj``."""
    if inspect.isclass(obj):
        return "autoexception" if issubclass(obj, BaseException) else "autoclass"
    if inspect.isfunction(obj) or inspect.isbuiltin(obj):
        return "autofunction"
    return "autodata"


def entries_rst(qualified: Iterable[str], module: str | None = None) -> str:
    """A summary table of the qualified names and then each one's autodoc entry (classes with their public
    members); ``module``: the page's current module, which the table's names are given relative to."""
    names = list(qualified)
    short = [n.removeprefix(f"{module}.") if module else n for n in names]
    lines = [".. autosummary::", "   :nosignatures:", ""] + [f"   {n}" for n in short] + [""]
    for name in names:
        directive = directive_for(lookup(name))
        lines += [f".. {directive}:: {name}"]
        if directive in ("autoclass", "autoexception"):
            lines += ["   :members:"]
        if directive == "autoexception":
            lines += ["   :show-inheritance:"]  # what an error also is (InvalidParametersError: a ValueError)
        lines += [""]
    return "\n".join(lines)


def names_rst(names: Iterable[str]) -> str:
    """The entries of names of ``delta_pin.__all__``, documented as ``delta_pin.<name>``."""
    exported = set(public_names())
    names = list(names)
    if unknown := [n for n in names if n not in exported]:
        raise ValueError(f"api-names: not in {PACKAGE}.__all__: {unknown}")
    return entries_rst(f"{PACKAGE}.{n}" for n in names)


def split_subpackage(subpackage: str) -> tuple[list[str], list[str]]:
    """The subpackage's public names split into (those ``delta_pin`` exports as the same object, the others)."""
    top = importlib.import_module(PACKAGE)
    module = importlib.import_module(subpackage)
    exported = set(public_names())
    shared, own = [], []
    for name in subpackage_names(subpackage):
        (shared if name in exported and getattr(top, name) is getattr(module, name) else own).append(name)
    return shared, own


def subpackage_rst(subpackage: str) -> str:
    """The subpackage's page body: its docstring, its names documented under ``delta_pin``, and the others'
    entries."""
    shared, own = split_subpackage(subpackage)
    lines = [f".. automodule:: {subpackage}", "   :no-members:"]
    if subpackage.rpartition(".")[2] in public_names():
        # delta_pin.identify is also the function of that name, which is documented as delta_pin.identify: the
        # module is not a second object of that name (its page is what a reference to it links to)
        lines.append("   :no-index:")
    lines.append("")
    if not shared and not own:
        lines += [f"It declares no public names of its own: what it provides is documented under "
                  f":py:mod:`{PACKAGE}`.", ""]
    if shared:
        links = ", ".join(f":py:obj:`{PACKAGE}.{n}`" for n in shared)
        lines += [".. rubric:: Documented under delta_pin", "",
                  f"Also ``{subpackage}.<name>``, the same objects: {links}.", ""]
    if own:
        lines += [f".. rubric:: Documented here ({len(own)})", "",
                  entries_rst((f"{subpackage}.{n}" for n in own), subpackage)]
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------------ the docstrings
_CODE = re.compile(r"(``.+?``|:\w+:`[^`]*`|`[^`]*`)")


def protect_bars(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """``autodoc-process-docstring``, before napoleon: ``|x|`` in a docstring is a norm or an absolute value (the
    package uses no substitutions), so every ``|`` outside code and roles is escaped."""
    for k, line in enumerate(lines):
        if "|" in line:
            parts = _CODE.split(line)
            lines[k] = "".join(p if i % 2 else p.replace("|", "\\|") for i, p in enumerate(parts))


def prose_attributes(napoleon_handler):  # type: ignore[no-untyped-def]
    """Napoleon's ``autodoc-process-docstring`` handler, except that an attribute's, a property's or a module
    constant's docstring is parsed as prose: napoleon would read a first line ``words: more words`` (the package's
    style, "The instants [s] where the acceleration jumps: 0, τ, T − τ, T") as ``type: description``. The type
    shown is the annotation's."""

    def handler(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
        return napoleon_handler(app, "method" if what in ("attribute", "property", "data") else what, name, obj,
                                options, lines)

    return handler


def constant_docstring(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """``autodoc-process-docstring``, first: a constant documented where it is re-exported (``delta_pin.design
    .DEFAULT_BOUNDS``) has no docstring there, and autodoc falls back to its type's (``dict``'s); the docstring
    written under its definition (the package's module that binds the same object and documents it) is used, or
    none."""
    if what != "data" or not lines or type(obj).__doc__ is None:
        return
    if "\n".join(lines).strip() != inspect.cleandoc(type(obj).__doc__).strip():
        return
    from sphinx.pycode import ModuleAnalyzer

    attribute = name.rpartition(".")[2]
    lines[:] = []
    for module_name, module in sorted(sys.modules.items()):
        if not module_name.startswith(PACKAGE) or getattr(module, attribute, None) is not obj:
            continue
        try:
            docs = ModuleAnalyzer.for_module(module_name).find_attr_docs()
        except Exception:  # a module without source (or unparsable): no docstring from it
            continue
        if (found := docs.get(("", attribute))) is not None:
            lines[:] = list(found)
            return


_QUALIFIED = re.compile(r"^(\s*)((?:Args|Arguments|Attributes|Raises|Returns|Yields|Warns)\s*\(.+\)):\s*$")
_ITEM = re.compile(r"^(\s+)([^\s:][^:]*?):\s+(.*)$")


def qualified_sections(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """``autodoc-process-docstring``, before napoleon: a Google section whose header qualifies it (``Raises
    (naming the first refused sample):``) is no section to napoleon; it becomes a rubric with that header over a
    field list of its items (``Error: why`` → ``:Error: why``), continuation lines kept."""
    out: list[str] = []
    k = 0
    while k < len(lines):
        m = _QUALIFIED.match(lines[k])
        if not m:
            out.append(lines[k])
            k += 1
            continue
        indent = m.group(1)
        out += [f"{indent}.. rubric:: {m.group(2)}", ""]
        k += 1
        while k < len(lines) and (not lines[k].strip() or lines[k].startswith(indent + " ")):
            line = lines[k]
            item = _ITEM.match(line)
            if item and len(item.group(1)) == len(indent) + 4:
                out.append(f"{indent}:{item.group(2)}: {item.group(3)}")
            else:
                out.append(indent + line[len(indent) + 4:] if line.strip() else "")
            k += 1
    lines[:] = out


_ATTRIBUTES = re.compile(r"^Attributes(?: \(.*\))?:\s*$")
_ENTRY = re.compile(r"^ {4}(\w+(?:, \w+)*)(?: \(.*?\))?:")


def described_attributes(lines: list[str]) -> set[str]:
    """The names a Google-style ``Attributes:`` section of a class docstring describes (``p, v, a: ...`` names
    three)."""
    names: set[str] = set()
    inside = False
    for line in lines:
        if _ATTRIBUTES.match(line):
            inside = True
        elif inside and line and not line.startswith(" "):
            inside = False
        elif inside and (m := _ENTRY.match(line)):
            names.update(n.strip() for n in m.group(1).split(","))
    return names


def remember_attributes(app, what, name, obj, options, lines):  # type: ignore[no-untyped-def]
    """``autodoc-process-docstring``, before napoleon: the attributes a class's docstring describes (its members
    of those names are then not documented a second time, see :func:`skip_described`)."""
    if what in ("class", "exception"):
        app.env.delta_pin_described = (name, described_attributes(lines))


def skip_described(app, what, name, obj, skip, options):  # type: ignore[no-untyped-def]
    """``autodoc-skip-member``: a member the class docstring's ``Attributes:`` already describes is skipped (one
    entry per attribute: a property and its line in ``Attributes:`` would be two of the same name)."""
    _, described = getattr(app.env, "delta_pin_described", ("", set()))
    if what in ("class", "exception") and name in described:
        return True
    return None


# ------------------------------------------------------------------------------------------- the cross-references
_SOURCE = re.compile(r"docstring of ([\w.]+)")


def _documented(env) -> dict[int, str]:  # type: ignore[no-untyped-def]
    """id(object) → the name it is documented under, for each class, function and container constant documented in
    the package."""
    cache = getattr(env, "_delta_pin_documented", None)
    if cache is None or cache[0] != len(env.domains["py"].objects):
        table: dict[int, str] = {}
        for name, entry in env.domains["py"].objects.items():
            if not name.startswith(PACKAGE + ".") or entry.objtype == "module":
                continue
            try:
                obj = lookup(name)
            except LookupError:
                continue
            # a class, a function, or a constant that is a non-empty container (an int, a string or () may be one
            # object under many unrelated names; a tuple bound by two modules is the one constant re-exported)
            if inspect.isclass(obj) or inspect.isfunction(obj) \
                    or (isinstance(obj, (tuple, list, dict, frozenset)) and len(obj) > 0):
                table.setdefault(id(obj), name)
        cache = (len(env.domains["py"].objects), table)
        env._delta_pin_documented = cache
    return cache[1]


def candidates(node) -> list[str]:  # type: ignore[no-untyped-def]
    """The full names a reference may mean, as Python would see the name in the docstring it is written in:
    ``delta_pin.…`` as written; a short name in the namespace of the documented object's definition (the
    docstring's source names it), then of the page's context (its module and class), then of the package."""
    target = node["reftarget"].lstrip("~.")
    if target.startswith(PACKAGE + "."):
        return [target]
    scopes: list[str] = []
    owners = [match.group(1)] if (match := _SOURCE.search(str(node.source or ""))) else []
    owners += _enclosing_objects(node)
    for owner in owners:
        scopes += _definition_scopes(owner)
        parts = owner.split(".")
        scopes += [".".join(parts[:i]) for i in range(len(parts), 0, -1)]
    module, cls = node.get("py:module"), node.get("py:class")
    if module:
        scopes += [f"{module}.{cls}"] if cls else []
        scopes += [module]
    scopes.append(PACKAGE)
    seen: dict[str, None] = {}
    for scope in scopes:
        if scope.startswith(PACKAGE):
            seen.setdefault(f"{scope}.{target}")
    head = target.partition(".")[0]
    for scope in scopes:
        if scope.startswith(PACKAGE) and (where := defined_below(scope, head)) is not None:
            seen.setdefault(where + target[len(head):])
            break
    return list(seen)


def _enclosing_objects(node) -> list[str]:  # type: ignore[no-untyped-def]
    """The documented objects a reference sits in: the entry (its signature or its fields) or the autosummary row
    (the row's first cell names the object)."""
    from docutils import nodes as dn
    from sphinx import addnodes

    found = []
    parent = node.parent
    while parent is not None:
        if isinstance(parent, addnodes.desc) and parent.children:
            sig = parent[0]
            if sig.get("fullname"):
                found.append(".".join(filter(None, [sig.get("module"), sig["fullname"]])))
        elif isinstance(parent, dn.row) and parent.children:
            # the row's object: its link, resolved already (cells resolve in order) or not yet
            for ref in parent[0].findall(lambda n: isinstance(n, (addnodes.pending_xref, dn.reference))):
                if isinstance(ref, dn.reference):
                    if str(ref.get("reftitle", "")).startswith(PACKAGE):
                        found.append(ref["reftitle"])
                    break
                target, module = ref["reftarget"], ref.get("py:module")
                found.append(target if target.startswith(PACKAGE) or not module else f"{module}.{target}")
                break
        parent = parent.parent
    return found


def _definition_scopes(dotted: str) -> list[str]:
    """Where the object ``dotted`` is defined: its class's path and its module (``delta_pin.Identification.fixed``
    → ``delta_pin.identify.estimate.Identification``, ``delta_pin.identify.estimate``)."""
    parts = dotted.split(".")
    for i in range(len(parts), 1, -1):
        try:
            obj = lookup(".".join(parts[:i]))
        except LookupError:
            continue
        module = getattr(obj, "__module__", None)
        if not isinstance(module, str) or not module.startswith(PACKAGE):
            continue
        qualname = getattr(obj, "__qualname__", "")
        scopes = [f"{module}.{qualname}"] if inspect.isclass(obj) and qualname else []
        if "." in qualname:  # a method: its class
            scopes.append(f"{module}.{qualname.rpartition('.')[0]}")
        packages = module.split(".")
        return [*scopes, *(".".join(packages[:i]) for i in range(len(packages), 0, -1))]
    return []


_BELOW: dict[tuple[str, str, int], str | None] = {}


def defined_below(scope: str, name: str) -> str | None:
    """The one module at or below the package ``scope`` that binds ``name`` (its full name), when exactly one
    object of that name is bound there: a docstring's short reference to a sibling module's constant."""
    key = (scope, name, len(sys.modules))
    if key not in _BELOW:
        _BELOW[key] = _defined_below(scope, name)
    return _BELOW[key]


def _defined_below(scope: str, name: str) -> str | None:
    # A package's lazy ``__all__`` binds its names only once they are first read, so whether
    # ``vars(package)`` holds one depends on what ran before; read them to make the answer not.
    found: dict[int, list[str]] = {}
    for module_name, module in sorted(sys.modules.items()):
        if not (module_name == scope or module_name.startswith(scope + ".")):
            continue
        if name in vars(module):
            obj = vars(module)[name]
        elif name in getattr(module, "__all__", ()):
            obj = getattr(module, name)
        else:
            continue
        found.setdefault(id(obj), []).append(module_name)
    if len(found) != 1:
        return None
    # the shortest path is the public one: the package that exports it, not the module defining it
    return min(next(iter(found.values())), key=lambda m: (m.count("."), m)) + "." + name


def _subpackage_page(env, dotted: str) -> str | None:  # type: ignore[no-untyped-def]
    """The API page of the subpackage ``dotted`` is in (``delta_pin.calibrate.fit`` → ``api/subpackages/calibrate``)."""
    parts = dotted.split(".")[1:]
    for i in range(len(parts), 0, -1):
        doc = "api/subpackages/" + ".".join(parts[:i])
        if doc in env.found_docs:
            return doc
    return "api/index" if "api/index" in env.found_docs else None


def alias_target(env, full: str) -> str | None:  # type: ignore[no-untyped-def]
    """The name under which the object ``full`` (a path as defined) is documented, or None."""
    objects = env.domains["py"].objects
    if full in objects:
        return full
    documented = _documented(env)
    parts = full.split(".")
    for i in range(len(parts), 1, -1):
        try:
            obj = lookup(".".join(parts[:i]))
        except LookupError:
            continue
        if (name := documented.get(id(obj))) is not None:
            candidate = ".".join([name, *parts[i:]])
            if candidate in objects:
                return candidate
        break  # the longest name that exists is not documented: nothing shorter means it
    return None


def resolve_alias(app, env, node, contnode):  # type: ignore[no-untyped-def]
    """``missing-reference``: link a reference to a documented object by the path it is defined at, or by a short
    name as its docstring's module sees it, to that object's entry; a module to its subpackage's page."""
    if node.get("refdomain") != "py":
        return None
    from sphinx.util.nodes import make_refnode

    domain = env.domains["py"]
    for full in candidates(node):
        if node["reftype"] == "mod":
            try:
                is_module = isinstance(lookup(full), types.ModuleType)
            except LookupError:
                continue
            if is_module and (page := _subpackage_page(env, full)) is not None:
                return make_refnode(app.builder, node["refdoc"], page, "", contnode, full)
            continue
        if (target := alias_target(env, full)) is not None:
            return domain.resolve_xref(env, node["refdoc"], app.builder, "obj", target, node, contnode)
    return None


def _stdlib_or_third_party(target: str) -> bool:
    top = target.split(".")[0]
    return top in sys.stdlib_module_names or target.startswith(EXTERNAL_PREFIXES)


def undocumented_but_real(app, domain, node) -> bool | None:  # type: ignore[no-untyped-def]
    """``warn-missing-reference``: True (no warning; the name is shown as code, unlinked) for a name of the package
    that exists but is not public, and for a standard-library or third-party name that no loaded inventory holds
    (their documentation is not this project's to keep complete); None, the warning stands, for anything else —
    a typo or a moved name above all."""
    if domain is None or domain.name != "py":
        return None
    for full in candidates(node):
        try:
            lookup(full)
        except LookupError:
            continue
        app.env.delta_pin_unlinked = getattr(app.env, "delta_pin_unlinked", set()) | {full}
        return True
    return True if _stdlib_or_third_party(node["reftarget"].lstrip("~.")) else None


def report_unlinked(app, exception) -> None:  # type: ignore[no-untyped-def]
    """``build-finished``: how many of the package's names the docstrings refer to are not public (shown as code,
    unlinked), so that a name that should be public is seen."""
    if exception is None and (names := getattr(app.env, "delta_pin_unlinked", None)):
        from sphinx.util import logging

        logging.getLogger(__name__).info("api_reference: %d non-public names referred to, shown unlinked: %s",
                                         len(names), ", ".join(sorted(names)))


def setup(app):  # type: ignore[no-untyped-def]  # Sphinx's entry point
    from docutils import nodes
    from sphinx.util.docutils import SphinxDirective
    from sphinx.util.parsing import nested_parse_to_nodes

    class ApiNames(SphinxDirective):
        has_content = True

        def run(self) -> list[nodes.Node]:
            names = [line.strip() for line in self.content if line.strip()]
            return nested_parse_to_nodes(self.state, names_rst(names), source="<api-names>")

    class ApiSubpackage(SphinxDirective):
        required_arguments = 1

        def run(self) -> list[nodes.Node]:
            return nested_parse_to_nodes(self.state, subpackage_rst(self.arguments[0]),
                                         source=f"<api-subpackage {self.arguments[0]}>")

    app.add_directive("api-names", ApiNames)
    app.add_directive("api-subpackage", ApiSubpackage)
    # before napoleon (priority 500) turns the Google sections into reStructuredText
    app.connect("autodoc-process-docstring", protect_bars, priority=400)
    app.connect("autodoc-process-docstring", remember_attributes, priority=400)
    app.connect("autodoc-process-docstring", qualified_sections, priority=400)
    app.connect("autodoc-process-docstring", constant_docstring, priority=300)
    from sphinx.ext.napoleon import _process_docstring

    for listener in list(app.events.listeners["autodoc-process-docstring"]):
        if listener.handler is _process_docstring:
            app.disconnect(listener.id)
            app.connect("autodoc-process-docstring", prose_attributes(_process_docstring), priority=listener.priority)
    app.connect("autodoc-skip-member", skip_described)
    app.connect("missing-reference", resolve_alias)
    app.connect("warn-missing-reference", undocumented_but_real)
    app.connect("build-finished", report_unlinked)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
