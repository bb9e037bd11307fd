"""The one exception type that reaches users as a one-line message instead of a traceback."""


class BmiError(Exception):
    """A problem with the user's input (a file, a parameter, the environment).

    Stage scripts and the ``bmi`` command catch it, print ``error: <message>`` on one line
    and exit with status 2. The message names the file or key and what is wrong.
    """
