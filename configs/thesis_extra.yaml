# Extra e values at psi = pi/5 for the Chapter 6 sweep (issue 13: >= 5 steady e at pi/5; the thesis's own e list
# gives 4 steady ones in our DEM, e <= 0.6 being plugs): the thesis scene and protocol of configs/thesis.yaml
# (merged on top of it), e = 0.65, 0.75, 0.85, 0.9, two seeds each, in their own results folder.
#   ./run snakemake --cores 2 --configfile configs/thesis.yaml configs/thesis_extra.yaml
# Their Chapter 6 collection is merged into the shipped sweep's (chapter6_parts: the shipped parts are kept, the
# slip fit and the calibrated theory are redone over the union; docs/WORKFLOW.md "Extending the shipped sweep").
results: results/thesis_extra
e: [0.65, 0.75, 0.85, 0.9]
psi: ["pi/5"]
chapter6_part: thesis_extra
# the shipped 28-run sweep of configs/thesis.yaml (sessions 1-4, 22056 LAMMPS CPU s; its collection as shipped at
# b4ba8af): its groups are kept, this run's added
chapter6_parts: [docs/results/thesis/parts/thesis.h5]
