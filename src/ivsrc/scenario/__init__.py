"""One description of a closed-loop run: the :class:`Scenario` every tool takes.

May import: ``sim``, ``control``, ``model`` and the ground floor. ``analysis``,
``viz``, ``paper`` and the command line take scenarios; nothing here knows them.
"""
