# Accuracy instruments: work-precision report and stability matrix.
#   snakemake -c2 workprecision
#   snakemake -c2 stability
# Parameters: config["accuracy"] (config/config.yaml, validated by the schema). Every determinant
# reaches the scripts via params:.
# Not cached between workflows on purpose: these jobs measure wall time on *this* machine.
import os
import re
import sys

# the study's plan, next to its scripts; it imports no engine module
sys.path.insert(0, os.path.join(workflow.basedir, "workflow", "scripts"))
from accuracy_plan import cfg_for_disk, disk_label, stability_cases

ACC = config["accuracy"]
ACC_WP = ACC["workprecision"]
ACC_WP_DISKS = {disk_label(d): dict(d) for d in ACC_WP["disk_sets"][ACC_WP["disk_set"]]}
ACC_ST = ACC["stability"]
ACC_ST_CASES = {c["name"]: c for c in stability_cases(ACC_ST)}
# the engine the study runs and the study's own code (workflow/scripts: accuracy_lib, accuracy_plan)
ACC_ENGINE = engine_sources("brazilian", "tessellation", "limit", "io") + [
    os.path.join("workflow", "scripts", f)
    for f in ("accuracy_lib.py", "accuracy_plan.py")
]
ACC_WP_CFG = {k: v for k, v in ACC_WP.items() if k not in ("disk_sets", "disk_set")}


check_accuracy_settings(ACC_WP_DISKS, ACC_WP_CFG, ACC_ST_CASES)


wildcard_constraints:
    acc_disk="|".join(re.escape(k) for k in ACC_WP_DISKS) or "NONE",
    acc_case="|".join(re.escape(k) for k in ACC_ST_CASES) or "NONE",


rule workprecision_disk:
    input:
        engine=ACC_ENGINE,
        script="workflow/scripts/accuracy_workprecision.py",
        common="workflow/scripts/accuracy_common.py",
    output:
        table="results/accuracy/workprecision/{acc_disk}.parquet",
        curves="results/accuracy/workprecision/{acc_disk}_curves.parquet",
    log:
        "results/logs/accuracy/workprecision/{acc_disk}.log",
    conda:
        "../envs/bcm.yaml"
    threads: 1
    resources:
        runtime=600,
        mem_mb=2000,
    params:
        mode="disk",
        disk=lambda wc: ACC_WP_DISKS[wc.acc_disk],
        cfg=lambda wc: cfg_for_disk(ACC_WP_CFG, ACC_WP_DISKS[wc.acc_disk]),
    script:
        "../scripts/accuracy_workprecision.py"


rule workprecision:
    input:
        tables=expand(
            "results/accuracy/workprecision/{acc_disk}.parquet",
            acc_disk=sorted(ACC_WP_DISKS),
        ),
        script="workflow/scripts/accuracy_workprecision.py",
    output:
        csv="results/tables/work_precision.csv",
        png="results/figures/work_precision.png",
        pdf="results/figures/work_precision.pdf",
        report="results/accuracy/work_precision_report.md",
    log:
        "results/logs/accuracy/workprecision.log",
    conda:
        "../envs/bcm.yaml"
    params:
        mode="aggregate",
        cfg=ACC_WP_CFG,
    script:
        "../scripts/accuracy_workprecision.py"


rule stability_case:
    input:
        engine=ACC_ENGINE,
        script="workflow/scripts/accuracy_stability.py",
        common="workflow/scripts/accuracy_common.py",
    output:
        json="results/accuracy/stability/{acc_case}.json",
    log:
        "results/logs/accuracy/stability/{acc_case}.log",
    conda:
        "../envs/bcm.yaml"
    threads: 1
    resources:
        runtime=lambda wc: int(ACC_ST_CASES[wc.acc_case]["timeout"]) // 60 + 5,
        mem_mb=2000,
    params:
        mode="case",
        case=lambda wc: ACC_ST_CASES[wc.acc_case],
        cfg={k: v for k, v in ACC_ST.items() if k not in ("cases", "full_extra")},
    script:
        "../scripts/accuracy_stability.py"


rule stability:
    input:
        cases=expand(
            "results/accuracy/stability/{acc_case}.json", acc_case=list(ACC_ST_CASES)
        ),
        script="workflow/scripts/accuracy_stability.py",
    output:
        csv="results/tables/stability.csv",
        png="results/figures/stability.png",
        pdf="results/figures/stability.pdf",
        report="results/accuracy/stability_report.md",
    log:
        "results/logs/accuracy/stability.log",
    conda:
        "../envs/bcm.yaml"
    params:
        mode="aggregate",
    script:
        "../scripts/accuracy_stability.py"
