"""legged_gait: one policy, many gaits, for the Unitree Go1 on mujoco-warp + rsl-rl."""

from setuptools import find_packages, setup

setup(
    name="legged_gait",
    version="0.1.0",
    description="Multiple gaits within a latent space for quadruped robots (CAMP) on mujoco-warp and rsl-rl",
    python_requires=">=3.11",
    # resources/ (Go1 model, CAMP dataset, shipped policies) stays at the repository root and is installed as the
    # package data legged_gait/resources/ (legged_gait.robots.go1.resource_path finds either)
    packages=[*find_packages(include=["legged_gait", "legged_gait.*"]), "legged_gait.resources"],
    package_dir={"legged_gait.resources": "resources"},
    package_data={"legged_gait.resources": ["**/*.xml", "**/*.npz", "**/*.md", "**/*.pt", "**/*.onnx", "**/*.json"]},
    include_package_data=True,
    install_requires=[
        # torch 2.13.0 is the CPU build on the CI/dev machines; the range keeps pip from pulling CUDA wheels.
        "torch>=2.6,<2.14",
        "rsl-rl-lib==5.5.1",
        "mujoco==4.0.0",
        "mujoco-warp==4.0.0",
        "warp-lang==1.19.0",
        "numpy",
        "tensorboard",
        "pyyaml",
    ],
    extras_require={
        # trajectory optimization for the CAMP dataset (CasADi ships IPOPT)
        "motion": ["casadi>=3.6"],
        # plots, video, t-SNE of the latent space
        "viz": ["matplotlib>=3.7", "imageio>=2.30", "imageio-ffmpeg>=0.5", "scikit-learn>=1.3"],
        # the deployable policy.onnx in sim2sim.py (onnxruntime is ~80 MB installed: not part of dev / the CI set-up;
        # the test that runs policy.onnx skips without it)
        "onnx": ["onnxruntime>=1.17"],
        "dev": [
            "pytest>=8",
            "ruff>=0.5",
            "mypy>=1.14",  # the README's test command type-checks the package (config: pyproject.toml)
            "casadi>=3.6",
            "matplotlib>=3.7",
            "imageio>=2.30",
            "imageio-ffmpeg>=0.5",
            "scikit-learn>=1.3",
        ],
    },
    entry_points={
        "console_scripts": [
            "legged-gait-train=legged_gait.scripts.train:cli",
            "legged-gait-play=legged_gait.scripts.play:cli",
        ]
    },
)
