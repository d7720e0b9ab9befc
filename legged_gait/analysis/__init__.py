"""Evaluation and analysis of trained gait policies (paper, Sec. "Results and Discussion").

* :mod:`~legged_gait.analysis.metrics`: tracking RMSE, gait fidelity from foot contacts, circular statistics, DTW;
* :mod:`~legged_gait.analysis.rollout`: evaluation envs (test tracks, the play variant: randomization off) built
  with their worlds' gaits, groups and commands, several actors batched in one env, latent injection into the actor
  (slerp transitions);
* :mod:`~legged_gait.analysis.conditions`: the tests' settings, table rows and columns (plain data);
* :mod:`~legged_gait.analysis.protocol`: the agile / robust tests of the ablation table and the gait-fidelity test;
* :mod:`~legged_gait.analysis.tables`: Markdown / CSV writers in the paper's layout (conditions only, no protocol);
* :mod:`~legged_gait.analysis.latent_space`: z_t recordings of the gait skills, t-SNE, DTW matrix;
* :mod:`~legged_gait.analysis.play`: scheduled rollouts with smooth latent transitions, video and plots;
* :mod:`~legged_gait.analysis.sim2sim`: the exported policy in native MuJoCo with the deploy-time observations;
* :mod:`~legged_gait.analysis.render`, :mod:`~legged_gait.analysis.plots`: offscreen video, figures;
* :mod:`~legged_gait.analysis.smoke`: randomly initialised checkpoints for pipeline checks and tests.
* :mod:`~legged_gait.analysis.camp_signal`: the CAMP style reward's signal on the dataset (a discriminator trained
  against policy-like negatives, scored on held-out clips; ``scripts/camp_signal.py``).

Everything imports lazily from the scripts under ``legged_gait/scripts``; nothing here needs a GPU.
"""
