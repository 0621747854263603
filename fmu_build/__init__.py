"""Generate and package the project's FMUs from the variable tables in ``fmu_src/models``.

The build tool: it needs the checkout and is not shipped in the wheel.  ``build_fmu.py`` is the
command line; this package holds the steps: reading a variable table (the runtime's reader,
:mod:`cosim.engine.variables`, which the FMUs' users need too), writing modelDescription.xml
and buildDescription.xml (:mod:`xml_writer`), writing the C variable table and defaults
(:mod:`codegen`), and staging, compiling (through ``fmpy.build``) and zipping an FMU
(:mod:`package`).
"""
