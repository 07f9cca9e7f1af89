"""Rollout generation: the episode runner that films an agent's episodes (through evalapp.agents.episodes), the
video writer, and persisted jobs run by a worker; agents and reference videos live in evalapp.agents. See
docs/rollout.md.

Public API::

    from evalapp.agents.registry import AgentSpec, make_spec, load_agent_file, save_agent, get_agent, resolve_agents
    from evalapp.agents.seeds import world_seed
    from evalapp.rollout.runner import EpisodeSpec, resolve_tasks, plan_episodes, run_unit
    from evalapp.rollout.execute import run_rollout, RolloutSummary
    from evalapp.rollout.jobs import create_job, list_jobs, get_job, request_cancel, claim_next, run_job, run_worker
    from evalapp.agents.references import References
    from evalapp.rollout.programmatic import programmatic_report
    from evalapp.rollout.demo import ensure_demo
"""
