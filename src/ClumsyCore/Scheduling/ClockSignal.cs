namespace ClumsyCore;

/// <summary>
/// A manual-reset event that threads wait for through a <see cref="DriveClock"/>, so a virtual
/// clock knows the waiter is idle and a real-time clock can wake it precisely.
/// </summary>
/// <remarks>
/// <see cref="Set"/>, <see cref="Reset"/> and <see cref="IsSet"/> may be called from any thread.
/// A set signal stays set until <see cref="Reset"/>; waits do not consume it.
/// </remarks>
public abstract class ClockSignal
{
    private protected ClockSignal(DriveClock clock)
    {
        Clock = clock;
    }

    /// <summary>The clock this signal belongs to.</summary>
    public DriveClock Clock { get; }

    /// <summary>Whether the signal is set.</summary>
    public abstract bool IsSet { get; }

    /// <summary>Sets the signal and wakes every thread waiting for it.</summary>
    public void Set() => SetCore();

    /// <summary>Clears the signal.</summary>
    public void Reset() => ResetCore();

    /// <summary>Sets the signal and wakes its waiters.</summary>
    private protected abstract void SetCore();

    /// <summary>Clears the signal.</summary>
    private protected abstract void ResetCore();
}
