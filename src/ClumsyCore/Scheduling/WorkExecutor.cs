namespace ClumsyCore;

/// <summary>
/// What runs a <see cref="DriveWork"/>: a <see cref="DedicatedExecutor"/> (one thread for one work)
/// or a <see cref="SchedulerWorker"/> (one thread for the works of many tasks). A task's works keep
/// their executor for their whole life.
/// </summary>
/// <remarks>
/// <see cref="Add"/> and <see cref="Wake"/> may be called from any thread; <see cref="Running"/> is
/// written by the works on the executor's own thread, which is the only one that runs them.
/// </remarks>
internal abstract class WorkExecutor
{
    /// <summary>The executor whose thread this is, or null.</summary>
    [ThreadStatic]
    private static WorkExecutor? t_executor;

    /// <summary>
    /// The task whose work the executor is running now (its thread only; set by the works around
    /// each call into the task's code): a field, not a thread-static, since on a shared worker it
    /// changes on every tick.
    /// </summary>
    internal DriveTask? Running;

    /// <summary>The task whose movement or conditions run on the calling thread, or null: the one "current task".</summary>
    public static DriveTask? RunningOnThisThread => t_executor?.Running;

    /// <summary>What the executor's thread obtained from the operating system.</summary>
    public GrantedPriority Granted { get; protected set; }

    /// <summary>Whether it runs the works of many tasks (a shared scheduler's worker).</summary>
    public abstract bool IsShared { get; }

    /// <summary>Whether the calling thread is the executor's.</summary>
    public abstract bool IsCurrentThread { get; }

    /// <summary>Starts running <paramref name="work"/>: its first deadline is what its <see cref="DriveWork.Replan"/> says, on the executor's thread.</summary>
    /// <param name="work">A work whose <see cref="DriveWork.Host"/> is this executor.</param>
    public abstract void Add(DriveWork work);

    /// <summary>Has <paramref name="work"/> replanned at once (a stop, a new condition); any thread. Before <see cref="Add"/> it does nothing: the first replan comes with the add.</summary>
    /// <param name="work">A work of this executor.</param>
    public abstract void Wake(DriveWork work);

    /// <summary>The task has ended (all its works finished, or its start failed): forget it.</summary>
    /// <param name="task">The task.</param>
    public virtual void TaskEnded(DriveTask task)
    {
    }

    /// <summary>Waits until the executor's thread has ended, if it is the task's own; a shared worker goes on.</summary>
    public virtual void Join()
    {
    }

    /// <summary>Marks the calling thread as this executor's; call first on the thread.</summary>
    protected void EnterThread() => t_executor = this;

    /// <summary>Unmarks the calling thread; call last on the thread.</summary>
    protected static void LeaveThread() => t_executor = null;
}
