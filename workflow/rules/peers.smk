# LMGC90 side by side (`snakemake -c2 peers`; not part of `all`): builds LMGC90 3.0.0 once into a
# cache directory keyed on its source archive's sha256 (benchmarks/peers/lmgc90/ensure_lmgc90.sh,
# outside the project), then crushes the same disks in LMGC90 and in bcm (`point` and `lmgc90`
# laws, plain NLGS, the same tolerance and sweep cap) and writes results/peers/lmgc90.md, the
# disk and speed table results/tables/peer_lmgc90.csv, the first step solved to convergence
# results/tables/peer_lmgc90_first_step.csv, the overlay of σ_F(ε) of LMGC90 and of bcm's two
# laws on one disk, the spring-loading table results/tables/peer_lmgc90_spring.csv and the
# `lmgc90` law's tables results/tables/peer_lmgc90_law{,_spring}.csv.
# Timings depend on the machine and on what else runs: one job, both codes in it.

PEER_DIR = "benchmarks/peers/lmgc90"
# The disks of the comparison: 3 sizes x 2 seeds x 3 mu_s x 2 platen steps, velocity loading
PEER_DISKS = (
    "--nv 100 150 200 --seeds 1 2 --mu 0 0.3 1 --steps 2e-7 2e-8 --tol 1e-6 --max-sweeps 3000 "
    "--max-steps 150 --stray frictional --bcm-extrapolate 0"
)
# The spring-loaded disks (bcm's production loading): n_v = 100, 2 seeds x 2 mu_s
PEER_SPRING = (
    "--loading spring --nv 100 --seeds 1 2 --mu 0 0.3 --steps 2e-3 --tol 1e-7 --max-sweeps 30000 "
    "--max-steps 3000 --stray frictional --bcm-extrapolate 0"
)


rule peers:
    input:
        "results/peers/lmgc90.md",
        "results/tables/peer_lmgc90_spring.csv",
        "results/tables/peer_lmgc90_law_spring.csv",


rule peer_lmgc90_build:
    input:
        f"{PEER_DIR}/ensure_lmgc90.sh",
    output:
        "results/peers/lmgc90_prefix.txt",
    log:
        "results/logs/peer_lmgc90_build.log",
    conda:
        "../envs/bcm.yaml"
    shell:
        "bash {input} > {output} 2> {log}"


rule peer_lmgc90_compare:
    input:
        prefix="results/peers/lmgc90_prefix.txt",
        driver=f"{PEER_DIR}/driver.py",
        side=f"{PEER_DIR}/lmgc_side.py",
        compare=f"{PEER_DIR}/compare.py",
    output:
        disks="results/tables/peer_lmgc90.csv",
        first="results/tables/peer_lmgc90_first_step.csv",
        first_mu03="results/tables/peer_lmgc90_first_step_mu0.3.csv",
        noscale="results/tables/peer_lmgc90_first_step_noscale.csv",
        extrap="results/tables/peer_lmgc90_bcm_extrapolate1.csv",
        stray="results/tables/peer_lmgc90_stray_cohesive.csv",
        order="results/tables/peer_lmgc90_order.csv",
        recup="results/tables/peer_lmgc90_recup_position.csv",
        noscale_crush="results/tables/peer_lmgc90_noscale_crush.csv",
        series=directory("results/peers/series"),
    log:
        "results/logs/peer_lmgc90_compare.log",
    conda:
        "../envs/bcm.yaml"
    threads: 1
    params:
        disks=PEER_DISKS,
        first="--nv 100 --seeds 1 --mu 0 0.3 --steps 2e-8 --tol 1e-8 --max-sweeps 3000 30000 300000 --first-step "
        "--stray frictional --bcm-extrapolate 0",
        first_mu03="--nv 100 --seeds 1 --mu 0.3 --steps 2e-8 --tol 1e-7 --max-sweeps 3000000 --first-step "
        "--stray frictional --bcm-extrapolate 0",
        noscale="--nv 100 --seeds 1 --mu 0 0.3 --steps 2e-8 --tol 1e-8 --max-sweeps 300000 --first-step "
        "--stray frictional --scale 1.0 --codes lmgc90",
        variants="--nv 100 150 200 --seeds 1 2 --mu 0 0.3 1 --steps 2e-7 2e-8 --tol 1e-6 --max-sweeps 3000 "
        "--max-steps 150",
        stray="--nv 100 150 200 --seeds 1 --mu 0 0.3 1 --steps 2e-7 2e-8 --tol 1e-6 --max-sweeps 3000 "
        "--max-steps 150",
        order="--nv 100 --seeds 1 2 --mu 0.3 1 --steps 2e-7 2e-8 --tol 1e-6 --max-sweeps 3000 --max-steps 150 "
        "--stray frictional --bcm-extrapolate 0 --lmgc90-order reverse --bcm-order storage",
        recup="--nv 100 150 200 --seeds 1 2 --mu 0.3 1 --steps 2e-7 2e-8 --tol 1e-6 --max-sweeps 3000 "
        "--max-steps 150 --stray frictional --lmgc90-recup-tol 1e-8 --codes lmgc90",
        noscale_crush="--nv 100 --seeds 1 --mu 0 0.3 --steps 2e-8 2e-7 --tol 1e-6 --max-sweeps 3000 --max-steps 150 "
        "--stray frictional --scale 1.0 --codes lmgc90",
    shell:
        "export LMGC90_PREFIX=$(cat {input.prefix}); ("
        "nice python {input.compare} {params.first} --csv {output.first} && "
        "nice python {input.compare} {params.first_mu03} --csv {output.first_mu03} && "
        "nice python {input.compare} {params.noscale} --csv {output.noscale} && "
        "nice python {input.compare} {params.disks} --codes lmgc90 bcm bcm_default --series-dir {output.series} "
        "--csv {output.disks} && "
        "nice python {input.compare} {params.variants} --codes bcm --csv {output.extrap} && "
        "nice python {input.compare} {params.stray} --stray cohesive --codes lmgc90 --csv {output.stray} && "
        "nice python {input.compare} {params.order} --csv {output.order} && "
        "nice python {input.compare} {params.recup} --csv {output.recup} && "
        "nice python {input.compare} {params.noscale_crush} --csv {output.noscale_crush}"
        ") > {log} 2>&1"


rule peer_lmgc90_law:
    # bcm's `lmgc90` law (LMGC90's status rule) on the disks of peer_lmgc90_compare and of
    # peer_lmgc90_spring, at their settings; bcm only: LMGC90's rows are in those rules' tables
    input:
        compare=f"{PEER_DIR}/compare.py",
    output:
        disks="results/tables/peer_lmgc90_law.csv",
        spring="results/tables/peer_lmgc90_law_spring.csv",
        series=directory("results/peers/series_law"),
    log:
        "results/logs/peer_lmgc90_law.log",
    conda:
        "../envs/bcm.yaml"
    threads: 1
    params:
        disks=PEER_DISKS,
        spring=PEER_SPRING,
    shell:
        "(nice python {input.compare} {params.disks} --codes bcm_lmgc90 --series-dir {output.series} "
        "--csv {output.disks} && "
        "nice python {input.compare} {params.spring} --codes bcm_lmgc90 --csv {output.spring}) > {log} 2>&1"


rule peer_lmgc90_spring:
    # spring loading (bcm's production mode) on the n_v = 100 disks, docs/peers.md "Spring loading"
    input:
        prefix="results/peers/lmgc90_prefix.txt",
        driver=f"{PEER_DIR}/driver.py",
        side=f"{PEER_DIR}/lmgc_side.py",
        compare=f"{PEER_DIR}/compare.py",
    output:
        disks="results/tables/peer_lmgc90_spring.csv",
        recup="results/tables/peer_lmgc90_spring_recup_position.csv",
    log:
        "results/logs/peer_lmgc90_spring.log",
    conda:
        "../envs/bcm.yaml"
    threads: 1
    params:
        disks=f"{PEER_SPRING} --codes lmgc90 bcm bcm_default",
        recup="--loading spring --nv 100 --seeds 1 2 --mu 0.3 --steps 2e-3 --tol 1e-7 --max-sweeps 30000 "
        "--max-steps 3000 --stray frictional --lmgc90-recup-tol 1e-8 --codes lmgc90",
    shell:
        "export LMGC90_PREFIX=$(cat {input.prefix}); ("
        "nice python {input.compare} {params.disks} --csv {output.disks} && "
        "nice python {input.compare} {params.recup} --csv {output.recup}"
        ") > {log} 2>&1"


rule peer_lmgc90_rungs:
    input:
        prefix="results/peers/lmgc90_prefix.txt",
        rungs=f"{PEER_DIR}/rungs.py",
        script=f"{PEER_DIR}/bisect_rungs.py",
    output:
        "results/tables/peer_lmgc90_rungs.csv",
    log:
        "results/logs/peer_lmgc90_rungs.log",
    conda:
        "../envs/bcm.yaml"
    shell:
        "export LMGC90_PREFIX=$(cat {input.prefix}); nice python {input.script} --csv {output} > {log} 2>&1"


rule peer_lmgc90_report:
    input:
        disks="results/tables/peer_lmgc90.csv",
        first="results/tables/peer_lmgc90_first_step.csv",
        first_mu03="results/tables/peer_lmgc90_first_step_mu0.3.csv",
        noscale="results/tables/peer_lmgc90_first_step_noscale.csv",
        extrap="results/tables/peer_lmgc90_bcm_extrapolate1.csv",
        stray="results/tables/peer_lmgc90_stray_cohesive.csv",
        order="results/tables/peer_lmgc90_order.csv",
        recup="results/tables/peer_lmgc90_recup_position.csv",
        series="results/peers/series",
        rungs="results/tables/peer_lmgc90_rungs.csv",
        law=rules.peer_lmgc90_law.output.disks,
        law_series=rules.peer_lmgc90_law.output.series,
        report=f"{PEER_DIR}/report.py",
    output:
        md="results/peers/lmgc90.md",
        png="results/peers/lmgc90_overlay.png",
    log:
        "results/logs/peer_lmgc90_report.log",
    conda:
        "../envs/bcm.yaml"
    shell:
        "python {input.report} --disks {input.disks} --first {input.first} {input.first_mu03} --noscale {input.noscale} "
        "--bcm-extrapolate1 {input.extrap} --stray-cohesive {input.stray} --order {input.order} "
        "--recup {input.recup} --rungs {input.rungs} --law {input.law} --series-dir {input.series} "
        "--law-series-dir {input.law_series} "
        "--md {output.md} --fig {output.png} > {log} 2>&1"
