"""3D pages: replays of planning results and scenes with their regions (meshcat, offline).

:mod:`hsplan.viewer.three` records meshcat commands without a server and writes the page;
:mod:`hsplan.viewer.meshes` prepares triangle meshes; :mod:`hsplan.viewer.replay` decides
what a page shows. Needs the ``viewer`` extra (``pip install 'hsplan[viewer]'``).
"""
