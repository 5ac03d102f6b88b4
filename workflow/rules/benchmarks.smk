# Speed report: results/benchmarks.md (NLGS kernel ns per update; one crush vs n_v at the defaults
# and for the plain-NLGS baseline, measured in the same job; cost exponent; sigma_p error of the
# defaults; the paper config priced with that cost curve). Not part of `all`: timings depend on the machine, so it runs only when asked for
# (`snakemake -c2 benchmarks`). One job on purpose: the ratios need both runs on an idle core.
rule benchmarks:
    input:
        crush="benchmarks/bench_crush.py",
        sweep="benchmarks/bench_sweep.py",
    output:
        md="results/benchmarks.md",
        table="results/tables/benchmarks_cost.csv",
        png="results/figures/cost_vs_nv.png",
        pdf="results/figures/cost_vs_nv.pdf",
    log:
        "results/logs/benchmarks.log",
    conda:
        "../envs/bcm.yaml"
    threads: bench_threads()
    params:
        nv=" ".join(str(v) for v in config["benchmarks"]["nv"]),
        lam=" ".join(str(v) for v in config["benchmarks"]["lam"]),
        other_lam_max_nv=config["benchmarks"]["other_lam_max_nv"],
        baseline_max_nv=config["benchmarks"]["baseline_max_nv"],
        reference_nv=" ".join(str(v) for v in config["benchmarks"]["reference_nv"]),
        kernel_nv=config["benchmarks"]["kernel_nv"],
        kernel_sweeps=config["benchmarks"]["kernel_sweeps"],
        stem=subpath(output.png, strip_suffix=".png"),
        # the paper config is priced, whatever config runs this rule (not an input: editing
        # config.yaml must not rerun an hour of timings)
        paper_config="config/config.yaml",
    shell:
        "python {input.crush} --nv {params.nv} --lam {params.lam} --other-lam-max-nv {params.other_lam_max_nv} "
        "--jobs {threads} --baseline-max-nv {params.baseline_max_nv} "
        "--reference-nv {params.reference_nv} --kernel-nv {params.kernel_nv} "
        "--kernel-sweeps {params.kernel_sweeps} --md {output.md} --csv {output.table} "
        "--fig {params.stem} --config {params.paper_config} > {log} 2>&1"
