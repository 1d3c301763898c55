namespace ClumsyCore;

/// <summary>
/// The last link of the safety chain: where a drive's commands go on to the motor controller.
/// A <see cref="DObject"/> with an output attached (<see cref="DObject.AttachOutput"/>) pushes to it
/// every command it accepts and every zeroing, synchronously, on the thread that wrote or zeroed
/// (the tick's own thread for a movement), and a <see cref="KeepAlive"/> on every control cycle of a
/// running DriveTask — so that a controller's own timeout stops the motor when the process hangs,
/// dies or stops ticking.
/// </summary>
/// <remarks>
/// <para><b>Order.</b> The calls of one drive never overlap and arrive in the order the drive saw
/// them: a command accepted before a stop is pushed before that stop's <see cref="Zero"/>, and no
/// command of a stopping DriveTask is pushed after it.</para>
/// <para><b>Threads.</b> Calls come from the movement's thread (commands, keep-alives), a stopping
/// thread, the watchdog or a zeroing lane of the pilot (zeroings). Keep each call short and bounded
/// in time (a write with a timeout): a call that hangs holds up its DriveTask, which the watchdog
/// then stops, and a <see cref="Zero"/> that hangs is reported as a drive that failed to zero while
/// the pilot's other drives are still zeroed.</para>
/// <para><b>Failures.</b> An exception from <see cref="Command"/> fails the write (the movement sees it
/// and its task faults, which zeroes the drives); from <see cref="KeepAlive"/>, it faults the running
/// DriveTask; from <see cref="Zero"/>, it is reported as a zeroing failure of the stop
/// (<see cref="DriveStoppedException.ZeroingFailure"/>).</para>
/// </remarks>
public interface IDriveOutput
{
    /// <summary>A command the drive accepted.</summary>
    /// <param name="speed">Drive-wheel speed, mm/s (finite).</param>
    /// <param name="angle">Steering angle, radians (finite).</param>
    void Command(double speed, double angle);

    /// <summary>The drive was zeroed (a stop, the watchdog, <see cref="PilotBase.DriveStop"/>): stop the motor now.</summary>
    void Zero();

    /// <summary>A control cycle of the running DriveTask completed: the program is alive and the last command holds.</summary>
    void KeepAlive();
}
