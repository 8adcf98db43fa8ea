"""The paper's mathematics: sensibility (A, L, the fibrations, SF_0), the kernel laws, the self-motion
manifold, the pose error, static force capacity and posture samplers. numpy and Drake math only."""
