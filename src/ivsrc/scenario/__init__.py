"""One description of a closed-loop run, the scenario every tool takes.

See :class:`~ivsrc.scenario.scenario.Scenario`.

May import: ``sim``, ``control``, ``model`` and the ground floor. ``analysis``,
``viz``, ``paper`` and the command line take scenarios; nothing here knows them.
"""
