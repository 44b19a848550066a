"""Asymmetric actor-critic for SB3 PPO: the actor sees what the motor unit measures, the
critic sees the simulation's privileged state as well.

The observation of an env with ``privileged=True`` is the deployable slice followed by the
simulation-only slice (``observation_layout``: every deployable entry comes first). This
policy's actor network reads the first ``actor_dim`` entries only, so the trained actor is
deployable as it is (``rwd_env.export`` writes just that slice's graph), while the value
function, used only in training, also sees torso pose and velocity, contacts, leg angles
and the randomised physics, which makes the advantage estimates less noisy under domain
randomisation (the asymmetric actor-critic of sim-to-real locomotion).

    PPO(AsymmetricActorCriticPolicy, env, policy_kwargs={"actor_dim": 34, ...})
"""

from __future__ import annotations

import torch
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn


def _mlp(n_in: int, layers: list[int], act: type[nn.Module]) -> tuple[nn.Sequential, int]:
    mods: list[nn.Module] = []
    for n in layers:
        mods += [nn.Linear(n_in, n), act()]
        n_in = n
    return nn.Sequential(*mods), n_in


class AsymmetricMlpExtractor(nn.Module):
    """Actor MLP on ``features[..., :actor_dim]``, critic MLP on all features."""

    def __init__(self, actor_dim: int, feature_dim: int, net_arch, activation_fn):
        super().__init__()
        if not 0 < actor_dim <= feature_dim:
            raise ValueError(f"actor_dim must be in (0, {feature_dim}], got {actor_dim}")
        if isinstance(net_arch, dict):
            pi, vf = list(net_arch.get("pi", [])), list(net_arch.get("vf", []))
        else:
            pi = vf = list(net_arch)
        self.actor_dim = int(actor_dim)
        self.policy_net, self.latent_dim_pi = _mlp(self.actor_dim, pi, activation_fn)
        self.value_net, self.latent_dim_vf = _mlp(feature_dim, vf, activation_fn)

    def forward(self, features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.forward_actor(features), self.forward_critic(features)

    def forward_actor(self, features: torch.Tensor) -> torch.Tensor:
        return self.policy_net(features[..., :self.actor_dim])

    def forward_critic(self, features: torch.Tensor) -> torch.Tensor:
        return self.value_net(features)


class AsymmetricActorCriticPolicy(ActorCriticPolicy):
    """``ActorCriticPolicy`` whose actor sees only the first ``actor_dim`` observations."""

    def __init__(self, *args, actor_dim: int, **kwargs):
        self.actor_dim = int(actor_dim)
        super().__init__(*args, **kwargs)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = AsymmetricMlpExtractor(self.actor_dim, self.features_dim,
                                                    self.net_arch, self.activation_fn)

    def _get_constructor_parameters(self) -> dict:
        return {**super()._get_constructor_parameters(), "actor_dim": self.actor_dim}


def actor_dim_of(policy) -> int | None:
    """The actor's input size of an SB3 policy, None when it reads all observations."""
    return getattr(policy.mlp_extractor, "actor_dim", None)
