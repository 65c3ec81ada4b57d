"""Navigation scenes: MJCF files with labelled objects, and everything to make, check and map them.

- ``vocabulary``, ``labels``: the 48 categories and the ``obj:<category>:<instance>`` convention.
- ``objects`` (+ ``furniture``, ``items``, ``meshes``): the object library.
- ``layout``, ``placement``, ``furnishing``, ``generator`` (+ ``mjcf``): the procedural apartments.
- ``occupancy`` (+ ``footprint``, ``topdown``): the occupancy grid and its top-down picture.
- ``checks``, ``importer``, ``library``, ``cli``: ``platform scenes list|generate|check|import``.
"""
