# The class body of bomac._core.InvalidInputError, compiled into the
# extension and run once when it is imported (rust/src/python/errors.rs), in
# a namespace whose __name__ is "bomac._core". Not an importable module.
#
# Why Python and not #[pyclass(extends=PyValueError)]: the wheel is built for
# the stable ABI from Python 3.10 (abi3-py310), where pyo3 cannot subclass a
# native exception type (it needs Python >= 3.12 under abi3).


class InvalidInputError(ValueError):
    """An argument has the wrong shape, type or value; the message names it.

    A :class:`ValueError`. ``str(err)`` is the message, which starts with
    the argument's name. The error also carries it structured, as
    ``name`` (the argument), ``kind`` (what is wrong, a short snake_case
    string such as ``"shape"``, ``"not_finite"`` or ``"out_of_range"``;
    ``"custom"`` when it is only said in words) and ``facts`` (a dict of the
    kind's fields, e.g. ``{"expected": (2, 2), "got": (3, 2), "note": None}``).
    It pickles with all three.

    Parameters
    ----------
    message : str
        The message.
    name : str, optional
        The argument it is about.
    kind : str, default "custom"
        What is wrong.
    facts : mapping, optional
        The kind's fields.
    """

    def __init__(self, message, *, name=None, kind="custom", facts=None):
        super().__init__(message)
        self.name = name
        self.kind = kind
        self.facts = {} if facts is None else dict(facts)

    def __reduce__(self):
        # The message as the argument, every attribute (name, kind, facts and
        # any added later, such as a case file's source and line) as state.
        return (type(self), (str(self),), dict(self.__dict__))
