namespace ClumsyCore;

/// <summary>
/// One action of a queue row: a name for the display and the work, usually one blocking DriveTask
/// (<see cref="Run"/>), or an asynchronous piece of work (<see cref="RunAsync"/>) that the queue awaits
/// without blocking anyone but its own thread.
/// </summary>
/// <remarks>
/// <para>A synchronous action runs on the queue's thread and ends when <see cref="Run"/> returns.</para>
/// <para>An asynchronous action is started on the queue's thread with a <see cref="CancellationToken"/>
/// that <see cref="SimpleAgvInterface.Stop"/> (and <see cref="SimpleAgvInterface.Dispose"/>) cancels; its
/// continuations run on the queue's thread too, unless the action leaves it (<c>ConfigureAwait(false)</c>,
/// <c>Task.Run</c>). The action ends when its task completes: a faulted task fails the row like an
/// exception thrown by a synchronous action, a cancelled one fails it with its
/// <see cref="OperationCanceledException"/>. When both are set, the queue runs <see cref="RunAsync"/>;
/// <see cref="Run"/> of an asynchronous action runs it to its end on the calling thread, blocking, with
/// a token that is never cancelled.</para>
/// </remarks>
/// <param name="Name">A name for progress displays and logs.</param>
/// <param name="Run">The work; runs on the queue's thread.</param>
public sealed record QueueAction(string Name, Action Run)
{
    /// <summary>The synchronous work (or the blocking form of <see cref="RunAsync"/>).</summary>
    private readonly Action _run = Run ?? throw new ArgumentNullException(nameof(Run));

    /// <summary>The asynchronous work, or null for a synchronous action.</summary>
    private readonly Func<CancellationToken, Task>? _runAsync;

    /// <summary>Makes an asynchronous action.</summary>
    /// <param name="name">A name for progress displays and logs.</param>
    /// <param name="runAsync">
    /// The work: started on the queue's thread with a token that <see cref="SimpleAgvInterface.Stop"/>
    /// cancels; must return a task (not null).
    /// </param>
    /// <exception cref="ArgumentNullException"><paramref name="name"/> or <paramref name="runAsync"/> is null.</exception>
    public QueueAction(string name, Func<CancellationToken, Task> runAsync)
        : this(name, Blocking(runAsync))
    {
        _runAsync = runAsync;
    }

    /// <summary>A name for progress displays and logs.</summary>
    public string Name { get; init; } = Name ?? throw new ArgumentNullException(nameof(Name));

    /// <summary>
    /// The work; runs on the queue's thread. For an asynchronous action, a blocking form of
    /// <see cref="RunAsync"/> (the queue never calls it). Setting it makes the action synchronous.
    /// </summary>
    public Action Run
    {
        get => _run;
        init
        {
            _run = value ?? throw new ArgumentNullException(nameof(value));
            _runAsync = null;
        }
    }

    /// <summary>
    /// The asynchronous work, or null for a synchronous action. Setting it makes the action
    /// asynchronous (and <see cref="Run"/> its blocking form).
    /// </summary>
    public Func<CancellationToken, Task>? RunAsync
    {
        get => _runAsync;
        init
        {
            ArgumentNullException.ThrowIfNull(value);
            _runAsync = value;
            _run = Blocking(value);
        }
    }

    /// <summary>Whether this is an asynchronous action (<see cref="RunAsync"/> is set).</summary>
    public bool IsAsync => _runAsync is not null;

    /// <summary>Makes an unnamed action.</summary>
    /// <param name="run">The work.</param>
    public static implicit operator QueueAction(Action run) => FromAction(run);

    /// <summary>Makes an unnamed asynchronous action.</summary>
    /// <param name="runAsync">The work; its token is cancelled by <see cref="SimpleAgvInterface.Stop"/>.</param>
    public static implicit operator QueueAction(Func<CancellationToken, Task> runAsync) => FromFunc(runAsync);

    /// <summary>Makes an unnamed action.</summary>
    /// <param name="run">The work.</param>
    /// <returns>The action, named "action".</returns>
    public static QueueAction FromAction(Action run)
    {
        ArgumentNullException.ThrowIfNull(run);
        return new QueueAction("action", run);
    }

    /// <summary>Makes an unnamed asynchronous action.</summary>
    /// <param name="runAsync">The work; its token is cancelled by <see cref="SimpleAgvInterface.Stop"/>.</param>
    /// <returns>The action, named "action".</returns>
    public static QueueAction FromFunc(Func<CancellationToken, Task> runAsync)
    {
        ArgumentNullException.ThrowIfNull(runAsync);
        return new QueueAction("action", runAsync);
    }

    /// <summary>The blocking form of an asynchronous action, for <see cref="Run"/>.</summary>
    private static Action Blocking(Func<CancellationToken, Task> runAsync)
    {
        ArgumentNullException.ThrowIfNull(runAsync);
        return () => (runAsync(CancellationToken.None) ?? throw new InvalidOperationException("The asynchronous action returned a null task.")).GetAwaiter().GetResult();
    }
}
