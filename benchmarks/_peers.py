"""The peers' published numbers, from the package (`fdo.evaluate.peers`, its ``peers.json``).

A script in this folder imports it at its top (``sys.path[0]`` is this folder when the script
runs); a test that loads such a script by its path puts this folder on ``sys.path`` first.
"""

from fdo.evaluate.peers import peer_cells, peer_names, peers_of_task

__all__ = ["peer_cells", "peer_names", "peers_of_task"]
