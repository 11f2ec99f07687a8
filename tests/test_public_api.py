import handoverkit


def test_every_public_name_resolves():
    for name in handoverkit.__all__:
        assert getattr(handoverkit, name) is not None, name


def test_importing_handoverkit_keeps_numpys_blas_to_one_thread_unless_told():
    """Small control-loop matrices on a BLAS thread pool are slow beside other work (docs/scaling.md)."""
    import subprocess
    import sys

    code = "import handoverkit, os; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in __import__("os").environ.items() if k != "OPENBLAS_NUM_THREADS"}
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "1"
    env["OPENBLAS_NUM_THREADS"] = "2"
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout.strip() == "2"
