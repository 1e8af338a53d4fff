"""granheat validation report (validation/report.py is the entry point).

Modules, in the order the report is built:

    runs     read the sweeps' run outputs (granheat.open) into run dicts: derived
             series, steady statistics, drift, snapshot analysis
    stats    steady-state means and autocorrelation-corrected errors
             (granheat.steady_statistics), tensor
             eigen-decompositions, power-law fits
    network  steady temperature field of a frozen contact network
             (scipy.sparse), k_steady
    recount  independent contact recount (scipy.spatial.cKDTree, Lees-Edwards
             images) and k_sum / sigma from it; brute-force reference
    claims   the claims table, one function per claim group; eq. 14 collapse
    figures  the PNG figures
    writer   REPORT.md
    text     number and Markdown table formatting
    cli      command line (main)
"""
