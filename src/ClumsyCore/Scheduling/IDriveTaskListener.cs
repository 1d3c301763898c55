namespace ClumsyCore;

/// <summary>
/// What the engine tells whoever drives the vehicle (the pilot) about a DriveTask's life. The
/// engine knows nothing of drives; the listener zeroes them and runs its watchdog from this.
/// </summary>
/// <remarks>Calls come from the engine's threads or the thread that stopped the task, never under an engine lock.</remarks>
internal interface IDriveTaskListener
{
    /// <summary>The clock DriveTasks on this listener run on.</summary>
    DriveClock Clock { get; }

    /// <summary>The vehicle's name, for the tags of its tasks' measurements; null for none.</summary>
    string? Name => null;

    /// <summary>A task is about to start; throw to refuse it (for example: the vehicle is already driven).</summary>
    void OnStarting(DriveTask task);

    /// <summary>
    /// A control cycle of <paramref name="task"/> completed (its movement's <c>MoveNext()</c> returned
    /// true), on the movement's thread: the pilot sends its drive outputs a keep-alive. Throwing faults
    /// the task. Called on every tick: must not allocate or block.
    /// </summary>
    void OnCycle(DriveTask task);

    /// <summary>
    /// A stop has been decided, on the thread that decided it, before the loop is woken.
    /// For every reason but <see cref="StopReason.Completed"/> the listener zeroes its drives and
    /// refuses any later write from the task. May be called a second time with
    /// <see cref="StopReason.Faulted"/> when disposing an iterator throws after a normal end.
    /// </summary>
    void OnStopping(DriveTask task, StopReason reason);

    /// <summary>The task has ended: every iterator is disposed. Called before <c>Wait()</c> returns.</summary>
    void OnEnded(DriveTask task);
}
