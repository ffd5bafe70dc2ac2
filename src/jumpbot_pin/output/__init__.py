"""What a run leaves behind: files, figures, the MeshCat scene and animations, the model summary.

Modules: ``files`` (CSV, ``summary.json``), ``plots`` (Figs. 9-10, signals), ``viewer`` (MeshCat),
``model_summary`` (``jumpbot model``). Imported module by module (``from jumpbot_pin.output.plots import
...``): matplotlib and MeshCat load only when they are used.
"""
