"""Rollout generation: a rollout as plan -> references -> run -> register (``execute``), the backends that
film its units (``backends``: here, worker processes, Ray), the episode runner joining an agent to the embedded
world (``runner``), persisted jobs run by a worker (``jobs``) and the demo set of ``evalapp up`` (``demo``). See
docs/rollout.md; the commands are in :mod:`evalapp.cli.rollout`.

Public API::

    from evalapp.agents.registry import AgentSpec, make_spec, load_agent_file, save_agent, get_agent, resolve_agents
    from evalapp.agents.seeds import world_seed
    from evalapp.agents.filming import EpisodeSpec, film_unit
    from evalapp.rollout.runner import resolve_tasks, plan_episodes, register_filmed
    from evalapp.rollout.execute import run_rollout, plan_rollout, make_references, run_plan, RolloutSummary
    from evalapp.rollout.backends import backend_for, Inline, ProcessPool, Ray, Filming
    from evalapp.rollout.jobs import create_job, list_jobs, get_job, request_cancel, claim_next, run_job, run_worker
    from evalapp.agents.references import References
    from evalapp.arena.programmatic import programmatic_report
    from evalapp.rollout.demo import ensure_demo
"""
