"""From a file to a checked run: :mod:`.config_loader`
(``load_config``: YAML, ``extends:``, model names, plugins, value checks), :mod:`.checks`
(the value checks), :mod:`.plugins` (a config's ``plugins:``), :mod:`.system_loader`
(``load_system``: a config and its model, checked against each other).

It sits above the controllers and the IK because a config's plugins register them.
"""
