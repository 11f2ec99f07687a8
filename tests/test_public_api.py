import handoverkit


def test_every_public_name_is_the_object_of_the_module_it_is_said_to_live_in():
    from importlib import import_module

    assert handoverkit.__all__ == ["__version__", *handoverkit._PUBLIC]
    for name, module in handoverkit._PUBLIC.items():
        assert getattr(handoverkit, name) is getattr(import_module(module), name), name


def test_importing_handoverkit_loads_no_heavy_module_until_a_name_is_used():
    import subprocess
    import sys

    code = ("import sys, handoverkit; heavy = ('numpy', 'mujoco', 'torch', 'open3d', 'mediapipe', 'handoverkit.sim')\n"
            "print([m for m in heavy if m in sys.modules]); handoverkit.SimWorld; print('mujoco' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[:2] == ["[]", "True"]


def test_the_version_is_the_installed_one():
    from importlib.metadata import version

    assert handoverkit.__version__ == version("handoverkit")


def test_importing_handoverkit_keeps_numpys_blas_to_one_thread_unless_told():
    """Small control-loop matrices on a BLAS thread pool are slow beside other work (docs/scaling.md)."""
    import subprocess
    import sys

    code = "import handoverkit, os; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in __import__("os").environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "2"
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "2"
