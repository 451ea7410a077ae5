"""What a person looks at: the Meshcat viewer, recordings and plots of results.

May import: ``sim``, ``control``, ``model`` and the ground floor; reads results only.
"""

import warnings

with warnings.catch_warnings():
    # ``import meshcat`` imports pyzmq's zmq.eventloop.ioloop, deprecated since pyzmq 17
    # (harmless: meshcat's server runs on tornado's loop); imported here, once, quietly.
    warnings.filterwarnings("ignore", "zmq.eventloop.ioloop is deprecated", DeprecationWarning)
    import zmq.eventloop.ioloop  # noqa: F401
