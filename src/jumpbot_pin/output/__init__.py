"""What a run leaves behind: files (``files``), figures (``plots``), the MeshCat scene and animations
(``viewer``) and the printed model summary (``model_summary``).

Imported module by module (``from jumpbot_pin.output.plots import ...``): matplotlib and MeshCat load only
when they are used.
"""
