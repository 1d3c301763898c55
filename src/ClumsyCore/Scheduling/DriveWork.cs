namespace ClumsyCore;

/// <summary>
/// A unit of a DriveTask's work as an executor runs it: the movement's ticks, or the conditions'
/// polls. This is the only way either runs (docs/ARCHITECTURE.md, "The executor contract").
/// </summary>
/// <remarks>
/// <para>The contract: <see cref="Replan"/> says when the work is next due (a timestamp on the task's
/// clock), or that it is <see cref="Idle"/> (nothing to do until woken) or <see cref="Finished"/>;
/// <see cref="Run"/> is called at or after that deadline, does one round and says the same about the
/// next. The executor calls <see cref="Replan"/> first, and again each time it is woken out of turn
/// (<see cref="WorkExecutor.Wake"/>: a stop, a new condition). Whatever it returns, a work that has
/// returned <see cref="Finished"/> has wound up — its iterators disposed on the executor's thread, the
/// task told — and is never called again.</para>
/// <para>Both executors drive it the same way: <see cref="DedicatedExecutor"/> on a thread of its own,
/// sleeping and spinning to each deadline; a <see cref="SchedulerWorker"/> among many others, from
/// its <see cref="WorkAgenda"/>. Only the executor's thread calls <see cref="Run"/> and
/// <see cref="Replan"/>.</para>
/// </remarks>
internal abstract class DriveWork
{
    /// <summary>Returned by <see cref="Run"/> and <see cref="Replan"/>: the work is finished.</summary>
    public const long Finished = -1;

    /// <summary>Returned by <see cref="Run"/> and <see cref="Replan"/>: nothing to do until woken.</summary>
    public const long Idle = -2;

    /// <summary>Creates a work.</summary>
    /// <param name="task">The task it belongs to (null only for the agenda's own tests).</param>
    /// <param name="host">The executor that runs it (null only for the agenda's own tests).</param>
    /// <param name="sortKey">Orders works due at one instant (lower first).</param>
    protected DriveWork(DriveTask? task, WorkExecutor? host, long sortKey)
    {
        Task = task!;
        Host = host!;
        SortKey = sortKey;
    }

    /// <summary>Orders works due at one instant: by task id, the movement before the conditions.</summary>
    public long SortKey { get; }

    /// <summary>The task.</summary>
    public DriveTask Task { get; }

    /// <summary>The executor that runs it, for its whole life.</summary>
    public WorkExecutor Host { get; }

    /// <summary>Bumped at every (re)scheduling; older agenda entries go stale. The executor's thread only.</summary>
    public long Version { get; set; }

    /// <summary>Whether it has returned <see cref="Finished"/>. The executor's thread only.</summary>
    public bool IsFinished { get; set; }

    /// <summary>Whether it was handed to its executor (<see cref="WorkExecutor.Add"/>). Under the executor's lock.</summary>
    public bool IsAdded { get; set; }

    /// <summary>How long before each deadline a dedicated executor spins instead of sleeping, in nanoseconds.</summary>
    public virtual long SpinNs => 0;

    /// <summary>Told, by a dedicated executor on a real-time clock, how late the thread woke from its timed sleep before a deadline.</summary>
    /// <param name="overshootNs">The wake-up's overshoot, ns (0 or more).</param>
    public virtual void ObserveWake(long overshootNs)
    {
    }

    /// <summary>Runs at or after its deadline; returns the next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</summary>
    /// <param name="now">The clock, read just before; set to a reading taken after the work ran.</param>
    /// <returns>The next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</returns>
    public abstract long Run(ref long now);

    /// <summary>Says when the work is next due: at the start, and when woken out of turn.</summary>
    /// <returns>The next deadline, <see cref="Finished"/> or <see cref="Idle"/>.</returns>
    public abstract long Replan();

    /// <summary>
    /// The executor failed around the work (not in it: its wait threw, or its thread could not be
    /// started): stop the task as faulted with <paramref name="error"/> and wind the work up, unless it
    /// already has. Called by a dedicated executor, and by the task when an executor cannot start; a
    /// shared worker whose own loop throws is a failure of the process, not of one task.
    /// </summary>
    /// <param name="error">What failed.</param>
    public abstract void Abort(Exception error);
}
