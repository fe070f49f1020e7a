# system: fit — the granular model (c0, f*) fitted to sediment data, and the data vs the
# granular fit and the continuum models (analysis/continuum.py) in one figure.


rule fit_sediment_data:
    input:
        data=config["fit"]["data"],
    output:
        json=layout.FIT_JSON,
        figure=report(layout.figure(layout.FIT_FIGURE), caption="../report/fit.rst", category="Fit"),
        figure_pdf=layout.figure(layout.FIT_FIGURE, "pdf"),
        models=report(layout.figure(layout.MODELS_FIGURE), caption="../report/models.rst", category="Fit"),
        models_pdf=layout.figure(layout.MODELS_FIGURE, "pdf"),
    params:
        c_water=config["fit"]["c_water_m_s"],
        c0=config["fit"]["c0_m_s"],
        f_star=config["fit"]["f_star_hz"],
    log:
        script=layout.rule_log("fit_sediment_data"),
    benchmark:
        layout.rule_benchmark("fit_sediment_data")
    conda:
        "../envs/grainsound.yaml"
    script:
        "../../scripts/fit_sediment_data.py"
