"""Rollout generation: agents (as data + code), the episode runner joining an agent to the embedded world,
the video writer, reference videos, and persisted jobs run by a worker. See docs/rollout.md.

Public API::

    from evalapp.rollout.agents import AgentSpec, make_spec, load_agent_file, save_agent, get_agent, resolve_agents
    from evalapp.rollout.runner import EpisodeSpec, world_seed, resolve_tasks, plan_episodes, run_unit
    from evalapp.rollout.execute import run_rollout, RolloutSummary
    from evalapp.rollout.jobs import create_job, list_jobs, get_job, request_cancel, claim_next, run_job, run_worker
    from evalapp.rollout.references import References
    from evalapp.rollout.demo import ensure_demo
"""
