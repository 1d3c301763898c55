namespace ClumsyCore;

/// <summary>
/// Base for drive outputs owned by a pilot: every write goes through the pilot's write gate, so
/// that once a DriveTask is stopping no write of it reaches the drive, even from a
/// <c>MoveNext()</c> that was still running when <see cref="PilotBase.DriveStop"/> zeroed it.
/// </summary>
/// <remarks>
/// Writes and reads may come from any thread; each write is atomic with respect to
/// <see cref="Zero"/> (both run under this writer's own lock, never the pilot's, so a writer that
/// hangs holds up no other). A refused write is counted in <see cref="PilotBase.RefusedWrites"/>.
/// A write from a DriveTask that does not drive this writer's pilot is refused with an exception.
/// </remarks>
public abstract class DriveWriter : IDriveWriter
{
    /// <summary>When the last accepted write happened.</summary>
    private long _lastWrite;

    /// <summary>Creates a writer registered with <paramref name="pilot"/>.</summary>
    /// <param name="pilot">The vehicle.</param>
    /// <param name="name">A name for logs and errors.</param>
    /// <exception cref="ArgumentNullException">An argument is null.</exception>
    protected DriveWriter(PilotBase pilot, string name)
    {
        ArgumentNullException.ThrowIfNull(pilot);
        ArgumentException.ThrowIfNullOrWhiteSpace(name);
        Pilot = pilot;
        Name = name;
        pilot.RegisterWriter(this);
    }

    /// <summary>The vehicle this drive belongs to.</summary>
    public PilotBase Pilot { get; }

    /// <inheritdoc/>
    public string Name { get; }

    /// <inheritdoc/>
    public abstract bool IsZero { get; }

    /// <inheritdoc/>
    public long LastWriteTimestamp => Volatile.Read(ref _lastWrite);

    /// <inheritdoc/>
    public void Zero()
    {
        Pilot.BeforeCommandChange();
        lock (WriterLock)
        {
            ZeroCore();
        }

        OnZeroed();
    }

    /// <summary>
    /// This writer's lock: every write and zeroing takes it. A write checks the pilot's gate under it,
    /// and a stop closes the gate before it zeroes (under it), so no write of a stopping task lands
    /// after the zero.
    /// </summary>
    internal Lock WriterLock { get; } = new();

    /// <summary>Sets every output to zero. Called under this writer's lock.</summary>
    protected abstract void ZeroCore();

    /// <summary>
    /// Called after every <see cref="Zero"/>, outside the gate lock, on the zeroing thread: pass the
    /// zeroing on to the hardware here. Default: nothing.
    /// </summary>
    protected virtual void OnZeroed()
    {
    }

    /// <summary>
    /// Applies <paramref name="apply"/> under this writer's lock unless the running DriveTask is
    /// stopping; returns whether it was applied.
    /// </summary>
    /// <typeparam name="TState">The state passed to <paramref name="apply"/>.</typeparam>
    /// <param name="apply">Sets the outputs; runs under this writer's lock, so keep it to field stores.</param>
    /// <param name="state">Passed to <paramref name="apply"/>.</param>
    /// <returns>True when written; false when refused because a stop is in progress.</returns>
    /// <exception cref="InvalidOperationException">
    /// Called from a DriveTask that does not drive this writer's pilot: a stop of that task would not
    /// stop this drive, so the write is refused and the task faults.
    /// </exception>
    protected bool TryWrite<TState>(Action<TState> apply, TState state)
    {
        ArgumentNullException.ThrowIfNull(apply);
        Pilot.ThrowIfForeignTask(Name);
        Pilot.BeforeCommandChange();
        bool accepted;
        lock (WriterLock)
        {
            accepted = Pilot.WritesAllowed();
            if (accepted)
            {
                apply(state);
                Volatile.Write(ref _lastWrite, Pilot.Clock.Timestamp);
            }
        }

        Pilot.AfterWrite(accepted);
        return accepted;
    }
}
