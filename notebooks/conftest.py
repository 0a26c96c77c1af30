"""nbval settings for the notebooks: widget and rich outputs are not compared.

As pythreejs's examples/conftest.py does: a widget's output is a view id that changes on
every run, so only plain text outputs are checked.
"""

SKIP_COMPARE = (
    "application/vnd.jupyter.widget-view+json",
    "application/vnd.jupyter.widget-state+json",
    "text/html",
    "application/javascript",
    "image/png",
)


def pytest_collectstart(collector):
    if collector.fspath and collector.fspath.ext == ".ipynb":
        collector.skip_compare += SKIP_COMPARE
