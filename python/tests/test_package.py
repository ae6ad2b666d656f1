"""The package: version, the .pyi stub agrees with the module, `cmake --install` gives an
importable package."""

import ast
import inspect
import os
import pathlib
import subprocess
import sys

import multirig
from conftest import BUILD, run_cli

STUB = pathlib.Path(multirig.__file__).with_name("__init__.pyi")


def test_version_is_the_clis():
    assert multirig.__version__ == run_cli("--version").stdout.strip()


def stub_docs():
    """{"name": doc, "Class.member": doc} of the stub's public functions, classes and members."""
    docs = {}
    for node in ast.parse(STUB.read_text()).body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)) and not node.name.startswith("_"):
            docs[node.name] = ast.get_docstring(node)
        if isinstance(node, ast.ClassDef):
            for m in node.body:
                if isinstance(m, ast.FunctionDef):
                    docs[f"{node.name}.{m.name}"] = ast.get_docstring(m)
    return docs


def runtime_doc(qualname):
    obj = multirig
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return inspect.getdoc(obj)


def test_stub_matches_the_module():
    docs = stub_docs()
    typed_dicts = {"FlatFile", "RenderedFile"}  # the stub's names for returned dicts, not runtime objects
    public = set(multirig.__all__) - {"__version__"}
    assert {n for n in docs if "." not in n} - typed_dicts == public
    for name, doc in docs.items():
        if name in typed_dicts:
            continue
        assert doc, f"{name} has no docstring in the stub"
        assert doc == runtime_doc(name), name
    # Every public member of the classes is in the stub.
    for cls in (multirig.DeepImage, multirig.Shot):
        members = {k for k in vars(cls) if not k.startswith("_")} | {
            k for k in ("__getitem__", "__contains__") if k in vars(cls)}
        assert members == {n.split(".")[1] for n in docs if n.startswith(cls.__name__ + ".")}


def test_cmake_install(tmp_path):
    subprocess.run(["cmake", "--install", str(BUILD), "--prefix", str(tmp_path), "--component",
                    "python"], check=True, capture_output=True)
    site = tmp_path / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / \
        "site-packages"
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", "import multirig; print(multirig.__file__, "
                          "multirig.__version__)"], env=env, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == [str(site / "multirig" / "__init__.py"), multirig.__version__]
    assert (site / "multirig" / "__init__.pyi").exists()
    assert (site / "multirig" / "py.typed").exists()


def test_stub_names_the_engines_of_the_registry():
    """The stub's _Engine literal and the docstrings list the engines `multirig composite --help`
    gives from the engine registry (engines/engine.h), so that a new engine cannot be left out."""
    help_text = run_cli("composite", "--help").stdout
    line = next(l for l in help_text.splitlines() if "--engine" in l)
    names = line.split("--engine", 1)[1].replace(" or ", ", ").replace("TEXT", "").strip()
    names = [n.strip() for n in names.split(",") if n.strip()]
    assert len(names) >= 2, line
    tree = ast.parse(STUB.read_text())
    literal = next(n.value for n in tree.body if isinstance(n, ast.Assign)
                   and getattr(n.targets[0], "id", "") == "_Engine")
    assert [e.value for e in literal.slice.elts] == names
    quoted = ", ".join(f'"{n}"' for n in names)
    for fn in ("composite", "composite_frame_arrays"):
        assert quoted in runtime_doc(fn), fn
