"""The book's figures, one module per topic, drawn in the style of :mod:`beltvib.io.plotting`.

The top layer of the package: a module here imports the study whose result it draws (:mod:`beltvib.studies`)
and the output layer (:mod:`beltvib.io`); nothing in the package imports it.

Each function takes a study's result and returns a :class:`matplotlib.figure.Figure` (or saves it with
:func:`beltvib.io.plotting.save_figure`); the modules are imported by name, e.g.
``from beltvib.figures import dns``.
"""


def check_result(result, cls, name):
    """``result`` when it is a ``cls`` (the result a figure draws), else ValueError naming ``name``, its type and
    the class allowed."""
    if not isinstance(result, cls):
        raise ValueError(f"{name} = {type(result).__name__} is not allowed; allowed: a "
                         f"{cls.__module__}.{cls.__qualname__}")
    return result


def check_directory(directory):
    """``directory`` as a Path when it is an existing folder, else ValueError naming it."""
    from pathlib import Path

    d = Path(directory)
    if not d.is_dir():
        raise ValueError(f"directory = {str(directory)!r} is not allowed; allowed: an existing folder")
    return d
