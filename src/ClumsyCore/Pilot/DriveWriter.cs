namespace ClumsyCore;

/// <summary>
/// Base for drive outputs owned by a pilot: every write goes through the pilot's write gate, so
/// that once a DriveTask is stopping no write of it reaches the drive, even from a
/// <c>MoveNext()</c> that was still running when <see cref="PilotBase.DriveStop"/> zeroed it.
/// </summary>
/// <remarks>
/// Writes and reads may come from any thread; each write is atomic with respect to
/// <see cref="Zero"/> (both run under the pilot's gate lock). A refused write is counted in
/// <see cref="PilotBase.RefusedWrites"/>.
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
        lock (Pilot.GateLock)
        {
            ZeroCore();
        }
    }

    /// <summary>Sets every output to zero. Called under the pilot's gate lock.</summary>
    protected abstract void ZeroCore();

    /// <summary>
    /// Applies <paramref name="apply"/> under the pilot's gate unless the running DriveTask is
    /// stopping; returns whether it was applied.
    /// </summary>
    /// <typeparam name="TState">The state passed to <paramref name="apply"/>.</typeparam>
    /// <param name="apply">Sets the outputs; runs under the gate lock, so keep it to field stores.</param>
    /// <param name="state">Passed to <paramref name="apply"/>.</param>
    /// <returns>True when written; false when refused because a stop is in progress.</returns>
    protected bool TryWrite<TState>(Action<TState> apply, TState state)
    {
        ArgumentNullException.ThrowIfNull(apply);
        Pilot.BeforeCommandChange();
        bool accepted;
        lock (Pilot.GateLock)
        {
            accepted = Pilot.WritesAllowedUnderGate();
            if (accepted)
            {
                apply(state);
                Volatile.Write(ref _lastWrite, Pilot.Clock.Timestamp);
            }
        }

        Pilot.AfterWrite(accepted);
        return accepted;
    }

    /// <summary>Reads under the gate lock, for a consistent view of several outputs.</summary>
    /// <typeparam name="T">What is read.</typeparam>
    /// <param name="read">Reads the outputs.</param>
    /// <returns>What <paramref name="read"/> returned.</returns>
    protected T ReadLocked<T>(Func<T> read)
    {
        ArgumentNullException.ThrowIfNull(read);
        lock (Pilot.GateLock)
        {
            return read();
        }
    }
}
