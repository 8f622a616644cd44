"""Errors that kinmix reports to its users.

Every bad parameter raises :class:`ParameterError`, whose message is one line
naming the field, the value and what is allowed.  The command-line interface
prints that line and exits with status 2.
"""


class KinmixError(Exception):
    """Base class of the errors kinmix raises on purpose."""


class ParameterError(KinmixError, ValueError):
    """A user-supplied value lies outside its allowed range.

    Parameters
    ----------
    field : str
        The name of the parameter, as the user spelled it (``phi``, ``x1`` ...).
    value : object
        The offending value.
    allowed : str
        What would have been accepted, e.g. ``"in (0, 1)"``.
    """

    def __init__(self, field, value, allowed):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field}: {value!r} is not allowed; must be {allowed}")


class UnknownPluginError(ParameterError):
    """A plugin name that no registry group knows."""

    def __init__(self, group, name, available):
        self.available = tuple(sorted(available))
        super().__init__(group, name, "one of: " + ", ".join(self.available))


class PluginError(KinmixError, RuntimeError):
    """A plugin broke its contract (what it returned is not what the interface promises).

    The message is one line naming the plugin and what was wrong.
    """


class SimulationError(KinmixError, RuntimeError):
    """A simulation that went bad: names the quantity and the step."""


class Interrupted(KinmixError):
    """A run stopped on request (SIGINT/SIGTERM); its checkpoint, if any, is up to date."""


class PhysicsWarning(UserWarning):
    """A result that is finite but unphysical or unreliable (e.g. a negative eta_k)."""


class PointsWarning(PhysicsWarning):
    """A :class:`PhysicsWarning` about ``count`` points of an array of mixtures: its message is
    ``template.format(count=count)``.  :func:`kinmix.evaluate`, which evaluates a large array of
    mixtures of more than two species block by block, sums the counts of one template."""

    def __init__(self, template: str, count: int):
        super().__init__(template.format(count=count))
        self.template = template
        self.count = int(count)


class ConvergenceError(KinmixError, ArithmeticError):
    """An iteration that did not converge at ``count`` mixtures (message ``template.format(count=count)``);
    counted over every block as :class:`PointsWarning` is."""

    def __init__(self, template: str, count: int):
        super().__init__(template.format(count=count))
        self.template = template
        self.count = int(count)
